"""Loading GLSL that lives beside its pass, with Python constants injected as ``#define``s.

``#include "common/bsdf.glsl"`` is resolved relative to the ``renderer/`` folder (then, for a user
method's own files, relative to the including file), once per file, so shared formulas exist in
one place. Constants used by both Python and GLSL are defined in
Python and passed as ``defines``; GLSL never restates them.
"""
from __future__ import annotations

import re
from pathlib import Path

from .context import check
from .errors import RendererError

ROOT = Path(__file__).parent
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.M)
GLSL_VERSION = "#version 430 core"


def _expand(path: Path, seen: set[Path], files: list[Path] | None = None) -> str:
    """The file's text with its includes expanded, once each. With ``files``, each file's text
    is set off with ``#line`` directives that number its lines as its own (source string
    ``files.index(file)``), so that a compile error names the file and line it is on
    (:func:`locate`)."""
    if path in seen:
        return ""
    seen.add(path)
    if files is not None:
        files.append(path)
    own = None if files is None else files.index(path)
    out = []
    for number, line in enumerate(path.read_text().split("\n"), start=1):
        m = _INCLUDE.match(line)
        if m is None:
            out.append(line)
            continue
        name = m.group(1)
        target = ROOT / name if (ROOT / name).is_file() else path.parent / name
        if not target.is_file():
            raise RendererError(f"{path}: #include \"{name}\" names no file (looked in "
                                f"{ROOT} and {path.parent})")
        out.append(f"// begin {name}")
        if files is not None and target not in seen:
            out.append(f"#line 1 {len(files)}")
        out.append(_expand(target, seen, files))
        out.append(f"// end {name}")
        if files is not None:
            out.append(f"#line {number + 1} {own}")
    return "\n".join(out)


_LOCATION = re.compile(r"\b(\d+):(\d+)\((\d+)\)")


def locate(log: str, path: Path) -> str:
    """A compile log's ``source:line(column)`` as ``file:line:column`` of the files that
    :func:`source` of ``path`` set off with ``#line`` (the shader and its includes)."""
    files: list[Path] = []
    _expand(Path(path), set(), files)

    def name(m: re.Match) -> str:
        k = int(m.group(1))
        where = files[k].name if k < len(files) else f"source {k}"
        return f"{where}:{m.group(2)}:{m.group(3)}"

    return _LOCATION.sub(name, log)


def _format(value) -> str:
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(float(value)) if "e" not in repr(value) else f"{value:.9e}"
    return str(value)


def source(path: Path, defines: dict | None = None) -> str:
    """The shader text: version line, defines, then the file with includes expanded."""
    lines = [GLSL_VERSION]
    for key, value in (defines or {}).items():
        lines.append(f"#define {key} {_format(value)}")
    lines.append("#line 1 0")
    return "\n".join(lines) + "\n" + _expand(Path(path), set(), [])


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


def _cached(ctx, key, build, what: str):
    global _compiled
    key = (id(ctx), *key)
    if key not in _PROGRAMS:
        built = build()
        check(ctx, what)  # before it is kept: a program GL refused is never handed out again
        _PROGRAMS[key] = built
        _compiled += 1
    return _PROGRAMS[key]


def program(ctx, folder: Path, *, vertex: str | None = None, fragment: str | None = None,
            defines: dict | None = None):
    """A vertex/fragment program from files in ``folder`` (default vertex: full-screen)."""
    vs = source(ROOT / "common" / "fullscreen.vert" if vertex is None else folder / vertex, defines)
    fs = source(folder / fragment, defines) if fragment else None
    return _cached(ctx, ("program", vs, fs),
                   lambda: ctx.program(vertex_shader=vs, fragment_shader=fs),
                   f"linking {folder.name}/{fragment or vertex}")


def compute(ctx, folder: Path, name: str, defines: dict | None = None):
    text = source(folder / name, defines)
    return _cached(ctx, ("compute", text), lambda: ctx.compute_shader(text),
                   f"compiling {folder.name}/{name}")
