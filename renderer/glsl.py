"""Loading GLSL that lives beside its pass, with Python constants injected as ``#define``s.

``#include "common/bsdf.glsl"`` is resolved relative to the ``renderer/`` folder (then, for a user
method's own files, relative to the including file), once per file, so shared formulas exist in
one place. Constants used by both Python and GLSL are defined in
Python and passed as ``defines``; GLSL never restates them.
"""
from __future__ import annotations

import re
from contextlib import contextmanager
from pathlib import Path

from .context import check
from .errors import RendererError

ROOT = Path(__file__).parent
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)
GLSL_VERSION = "#version 430 core"
#: The k-th file of a shader (itself, then its includes) numbers its lines from k * LINE_SPAN + 1:
#: the file is read back from the line number alone. The source-string number of ``#line`` is
#: not enough: Mesa 22.3 reports source 0 for an undeclared name in an included file (a
#: correct line, the wrong file), and NVIDIA's log has no source number to read.
LINE_SPAN = 100_000


_recordings: list[set[Path]] = []


@contextmanager
def recording():
    """The set of GLSL files read within the block (shaders and their includes, resolved):
    what the programs built there depend on (``ssgi compare --watch`` watches them)."""
    files: set[Path] = set()
    _recordings.append(files)
    try:
        yield files
    finally:
        # by identity: an inner block's set may equal an outer one's
        del _recordings[next(i for i, r in enumerate(_recordings) if r is files)]


def _expand(path: Path, seen: set[Path], files: list[Path] | None = None,
            deps: list | None = None) -> str:
    """The file's text with its includes expanded, once each. With ``files``, each file's text
    is set off with ``#line`` directives that number its lines as its own, offset by
    ``files.index(file) * LINE_SPAN``, so that a compile error names the file and line it is on
    (:func:`locate`). ``deps`` collects what the text was made from (:func:`_expanded`)."""
    # Once per file, whatever path names it: "sub/../x.glsl" is x.glsl (as written, an include
    # of itself through it recursed until the name was too long for the file system).
    key = path.resolve()
    if key in seen:
        if deps is not None:  # its text is in already, but a fresh expansion needs it there
            deps.append(("seen", path.absolute(), key, None))
        return ""
    seen.add(key)
    for recorded in _recordings:
        recorded.add(key)
    if files is not None:  # by the path that named it: a compile error cites that name
        files.append(path)
    own = None if files is None else len(files) - 1
    raw = path.read_bytes()
    if deps is not None:
        deps.append(("file", path.absolute(), key, raw))
    bom = len(b"\xef\xbb\xbf") if raw.startswith(b"\xef\xbb\xbf") else 0
    try:
        text = raw[bom:].decode("utf-8")  # an editor's byte-order mark is no GLSL token
    except UnicodeDecodeError as exc:
        raise RendererError(f"{path}: GLSL must be UTF-8 text; the byte at offset "
                            f"{bom + exc.start} is 0x{exc.object[exc.start]:02x}") from None
    out = []
    for number, line in enumerate(text.split("\n"), start=1):
        m = _INCLUDE.match(line)
        if m is None:
            out.append(line)
            continue
        name = m.group(1)
        # The including file's folder first, as C's quoted #include: a user's file named like
        # a built-in one ("common/random.glsl") had been replaced by it without a word
        local = path.parent / name
        target = local if local.is_file() else ROOT / name
        if deps is not None:  # a file made there later (or gone) changes which one is read
            deps.append(("site", local.absolute(), None, target is local))
        if not target.is_file():
            raise RendererError(f"{path}: #include \"{name}\" names no file (looked in "
                                f"{path.parent} and {ROOT})")
        out.append(f"// begin {name}")
        if files is not None and target.resolve() not in seen:
            out.append(f"#line {len(files) * LINE_SPAN + 1} 0")
        out.append(_expand(target, seen, files, deps))
        out.append(f"// end {name}")
        if files is not None:
            out.append(f"#line {own * LINE_SPAN + number + 1} 0")
    return "\n".join(out)


#: Expanded shader texts by absolute path as named (a file reached through a link in another
#: folder includes that folder's files): (text, what it was made from). A report asks for
#: some 900 programs, most of them texts already linked (glsl.program's cache), and expanding
#: them again had cost about 1.1 s of its 29 (3.4 ms for SSDO's six files).
_EXPANDED: dict[Path, tuple[str, tuple]] = {}


def _unchanged(deps) -> bool:
    """Whether a fresh expansion would read the same: each file it read by the same name,
    resolving to the same file (a link re-pointed is another file) and holding the same bytes;
    each include found where it was (the including file's folder first, or not there)."""
    for kind, path, resolved, value in deps:
        if kind == "site":
            if path.is_file() != value:
                return False
            continue
        try:
            if not path.is_file() or path.resolve() != resolved:
                return False
            if kind == "file" and resolved.read_bytes() != value:
                return False
        except OSError:
            return False
    return True


def _expanded(path: Path) -> str:
    """:func:`_expand` with numbered lines, made again only when :func:`_unchanged` says a fresh
    one could differ (by content, so an edit within the file system's timestamp tick is seen:
    ``ssgi compare --watch``); the files are recorded as a fresh expansion records them."""
    key = path.absolute()
    hit = _EXPANDED.get(key)
    if hit is not None and _unchanged(hit[1]):
        for recorded in _recordings:
            recorded.update(d[2] for d in hit[1] if d[0] == "file")
        return hit[0]
    deps: list = []
    text = _expand(path, set(), [], deps)
    _EXPANDED[key] = (text, tuple(deps))
    return text


# Mesa: "0:40(22): error"; NVIDIA: "0(40) : error"
_LOCATION = re.compile(r"\b\d+:(\d+)\((\d+)\)|\b\d+\((\d+)\)(?= :)")


def locate(log: str, path: Path) -> str:
    """A compile log's locations as ``file:line:column`` (``file:line`` where the driver gives
    no column) of the files :func:`source` of ``path`` numbered (the shader, its includes)."""
    files: list[Path] = []
    _expand(Path(path), set(), files)

    def name(m: re.Match) -> str:
        number = int(m.group(1) or m.group(3))
        k, line = divmod(number, LINE_SPAN)
        where = files[k].name if k < len(files) else f"source line {number}"
        return f"{where}:{line}" + (f":{m.group(2)}" if m.group(2) else "")

    return _LOCATION.sub(name, log)


def _format(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(float(value)) if "e" not in repr(value) else f"{value:.9e}"
    return str(value)


def source(path: Path, defines: dict | None = None, footer: str = "", *,
           guard: bool = False) -> str:
    """The shader text: version line, defines, then the file with includes expanded, then
    ``footer`` (code of ours that follows the file's own). ``guard``: the file's ``main`` runs
    inside one that then checks llvmpipe's loop limit (:mod:`renderer.loop_limit`)."""
    from . import loop_limit

    lines = [GLSL_VERSION]
    for key, value in {**(defines or {}), **loop_limit.defines()}.items():
        lines.append(f"#define {key} {_format(value)}")
    if guard:
        lines.append("#define main ssgi_pass_main")
    lines.append("#line 1 0")
    text = "\n".join(lines) + "\n" + _expanded(Path(path)) + footer
    if guard:
        text += ("\n#undef main\n" + loop_limit_glsl()
                 + "void main() {\n    ssgi_pass_main();\n    ssgi_check_loop_limit();\n}\n")
    return text


def loop_limit_glsl() -> str:
    """``common/loop_limit.glsl``: the probe every guarded ``main`` ends with."""
    from . import loop_limit

    return (ROOT / loop_limit.GLSL).read_text()


#: Linked programs by (context, shader texts): passes built from the same text share one, so a
#: knob value's new pass (other uniforms, the same shader) compiles nothing, and llvmpipe's
#: machine code for it, made at its first draw, is already there. Sharing is safe because every
#: pass sets all of its uniforms and bindings in each run; an edited file is other text, hence
#: another program (``ssgi compare --watch``).
_PROGRAMS: dict = {}
_compiled = 0


def compiled() -> int:
    """How many programs have been compiled in this process: a render that compiled one pays
    the first draw's cost (the pipeline spends its warm-up run only then)."""
    return _compiled


class ShaderError(RendererError):
    """A shader file does not compile or link: the driver's first error, located in the file
    it came from (the shader or one of its includes). Bad input, as any file a user edits is:
    ``ssgi compare --watch`` then waits for the next save instead of stopping."""

    def __init__(self, shaders: dict, log: str):
        lines = [ln.strip() for ln in log.splitlines() if ln.strip()]
        # moderngl heads each stage's log with its name ("fragment_shader"); the stage whose
        # log holds the first error names the file its line numbers belong to
        stage, first = None, ""
        for ln in lines:
            if ln in shaders:
                stage = ln
            elif "error" in ln.lower():
                first = ln
                break
        first = first or (lines[-1] if lines else "")
        shader = shaders.get(stage) or next(reversed(shaders.values()))
        super().__init__(f"shader {shader.name} does not compile: {locate(first, shader)}")
        self.shader = shader


def _cached(ctx, key, build, what: str, shaders: dict):
    global _compiled
    import moderngl

    key = (id(ctx), *key)
    if key not in _PROGRAMS:
        try:
            built = build()
        except moderngl.Error as exc:  # the compile or link log
            if re.search(r"out of memory", str(exc), re.IGNORECASE):
                raise  # the machine's resources, not the file (exit 3)
            raise ShaderError(shaders, str(exc)) from None
        check(ctx, what)  # before it is kept: a program GL refused is never handed out again
        _PROGRAMS[key] = built
        _compiled += 1
    return _PROGRAMS[key]


def program(ctx, folder: Path, *, vertex: str | None = None, fragment: str | None = None,
            defines: dict | None = None, fragment_footer: str = "", guard: bool = True):
    """A vertex/fragment program from files in ``folder`` (default vertex: full-screen). The
    fragment shader's ``main`` is guarded (:func:`source`) unless ``guard`` is False (a user
    method's interface renames ``main`` itself, and its footer runs the probe; the G-buffer and
    the shadow maps have no loops and keep a GPU's early depth test)."""
    vertex_path = ROOT / "common" / "fullscreen.vert" if vertex is None else folder / vertex
    vs = source(vertex_path, defines)
    fs = source(folder / fragment, defines, fragment_footer, guard=guard) if fragment else None
    shaders = {"vertex_shader": vertex_path,
               **({"fragment_shader": folder / fragment} if fragment else {})}
    return _cached(ctx, ("program", vs, fs),
                   lambda: ctx.program(vertex_shader=vs, fragment_shader=fs),
                   f"linking {folder.name}/{fragment or vertex}", shaders)


def set_kept(prog, name: str, value) -> None:
    """Set a uniform where the linked program kept it: the compiler drops one that only
    left-out code read (a kind the scene lacks: materials.kind_defines, lights.kind_defines)."""
    if name in prog:
        prog[name].value = value


def use_frame_textures(prog, frame, names) -> None:
    """Bind the frame's textures ``names`` to units 0, 1, ... and each sampler ``u_<name>`` the
    program kept to its unit (:func:`set_kept`)."""
    for unit, name in enumerate(names):
        frame.textures[name].use(unit)
        set_kept(prog, f"u_{name}", unit)


def compute(ctx, folder: Path, name: str, defines: dict | None = None):
    text = source(folder / name, defines, guard=True)
    return _cached(ctx, ("compute", text), lambda: ctx.compute_shader(text),
                   f"compiling {folder.name}/{name}", {"compute_shader": folder / name})
