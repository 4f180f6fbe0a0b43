"""Rules of the layout that the code itself can break: import cycles, constants restated in GLSL,
and the SSR pass depending on its own test harness.

Static checks only (``ast`` and regular expressions over the source files): nothing is imported
or compiled, so they run without a GL context or Mitsuba.
"""
from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from renderer import frame as renderer_frame
from tests.helpers import REPO

FIRST_PARTY = ("renderer", "groundtruth", "metrics", "scenes", "reports", "ssgi")

# Import cycles in files outside the SSR/HiZ layout change, tolerated until they are fixed: each
# entry is the exact set of modules of one strongly connected component. A listed cycle that no
# longer exists fails the test, so the list cannot go stale.
# Empty now: the one entry it held (to be removed by the registry work: renderer.registry <->
# renderer.usermethod) was removed by that work.
ALLOWED_CYCLES: tuple[frozenset[str], ...] = ()

GLSL_SUFFIXES = {".glsl", ".comp", ".frag", ".vert", ".geom", ".tesc", ".tese"}
_IDENT = re.compile(r"[A-Za-z_]\w*$")
_LAYOUT = re.compile(r"layout\s*\(([^)]*)\)")
_QUALIFIER = re.compile(r"\b(binding|local_size_[xyz])\s*=\s*([^,\s)]+)")
_DEFINE = re.compile(r"^\s*#\s*define\s+(\w+)", re.M)
_BIG = re.compile(r"(?<![\w.])1(\.0*)?[eE]\+?30(?!\d)")
# A bitwise & or | (not && / || / &= / |=) with an integer literal on either side.
_BIT_LITERAL = re.compile(r"(?<![&|])[&|](?![&|=])\s*\(?\s*\d|(?<![\w.])\d+[uU]?\s*[&|](?![&|=])")


# --- the import graph -------------------------------------------------------------------------

def module_files(root: Path, packages=FIRST_PARTY) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` under the given top-level packages."""
    out = {}
    for pkg in packages:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path, modules: set[str], packages=FIRST_PARTY) -> set[str]:
    """First-party modules that ``name`` imports anywhere in its file (module level, inside
    functions, under ``if``/``try``). Relative imports are resolved against the module's package;
    ``from pkg import x`` is an import of ``pkg.x`` when that is a module, else of ``pkg``.
    ``importlib.import_module`` calls are not seen."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for a in node.names:
                sub = f"{target}.{a.name}"
                found.add(sub if sub in modules else target)
    return {m for m in found if m.split(".")[0] in packages}


def import_graph(root: Path | None = None, packages=FIRST_PARTY) -> dict[str, set[str]]:
    files = module_files(REPO if root is None else root, packages)
    names = set(files)
    return {m: imports_of(m, p, names, packages) & names for m, p in files.items()}


def strongly_connected(graph: dict[str, set[str]]) -> list[set[str]]:
    """Tarjan's components (iterative), every node in exactly one."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            v, edges = work[-1]
            for w in edges:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = set()
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.add(w)
                        if w == v:
                            break
                    out.append(comp)
    return out


def cycles(graph: dict[str, set[str]]) -> list[set[str]]:
    return [c for c in strongly_connected(graph) if len(c) > 1]


def describe(graph: dict[str, set[str]], comp: set[str]) -> str:
    edges = "; ".join(f"{m} -> {', '.join(sorted(graph[m] & comp))}" for m in sorted(comp))
    return f"{{{', '.join(sorted(comp))}}}: {edges}"


def test_the_cycle_finder_finds_cycles(tmp_path):
    """The checker is not vacuous: a module-level, a function-level, a relative and a
    ``from pkg import name`` import that close cycles are all found, and a package ``__init__``
    that only re-exports its submodules is not a cycle."""
    pkg = tmp_path / "renderer"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "",
        "a.py": "from . import b\n",                              # a -> renderer.b (a module)
        "b.py": "def f():\n    from renderer.c import X\n",        # b -> c, inside a function
        "c.py": "import renderer.a\n",                             # c -> a: cycle a, b, c
        "sub/__init__.py": "from .x import X\n",                   # re-export: sub -> sub.x
        "sub/x.py": "from ..a import thing\nX = 1\n",              # x -> a; no cycle
        "sub/y.py": "from renderer.sub import X\n",                # y -> sub (X is a name)
        "d.py": "from .sub import y\n",
    }
    for rel, text in files.items():
        (pkg / rel).write_text(text)
    graph = import_graph(tmp_path, ("renderer",))
    assert graph["renderer.a"] == {"renderer.b"} and graph["renderer.sub.y"] == {"renderer.sub"}
    assert [sorted(c) for c in cycles(graph)] == [["renderer.a", "renderer.b", "renderer.c"]]
    (pkg / "sub/x.py").write_text("from . import y\nX = 1\n")     # sub -> x -> y -> sub
    assert sorted(map(sorted, cycles(import_graph(tmp_path, ("renderer",))))) == [
        ["renderer.a", "renderer.b", "renderer.c"],
        ["renderer.sub", "renderer.sub.x", "renderer.sub.y"]]


def test_no_import_cycles_among_first_party_modules():
    """No strongly connected component of more than one module in the import graph of renderer,
    groundtruth, metrics, scenes, reports and ssgi (every import statement, function-level ones
    included: a cycle hidden in a function is still two modules that cannot be understood, tested
    or moved apart).

    Package ``__init__`` files are NOT excluded, and need not be. An edge goes to the module an
    import names, not to the packages above it that Python also initialises, so the standard
    re-export pattern (``pkg/__init__`` doing ``from .sub import Name``) is only the edge
    ``pkg -> pkg.sub`` and closes no cycle. It becomes one only when a submodule imports a name
    from its own package (``from pkg import Name`` in ``pkg/sub2.py``, where ``Name`` is not a
    module), which is a real cycle: that submodule runs against a half-initialised package."""
    graph = import_graph()
    found = {frozenset(c) for c in cycles(graph)}
    allowed = set(ALLOWED_CYCLES)
    new = sorted((describe(graph, set(c)) for c in found - allowed))
    gone = sorted(", ".join(sorted(c)) for c in allowed - found)
    print("import cycles:", *([describe(graph, set(c)) for c in found] or ["none"]), sep="\n  ")
    assert not new, "import cycles (break them; do not list them):\n  " + "\n  ".join(new)
    assert not gone, "ALLOWED_CYCLES lists cycles that no longer exist; remove:\n  " + "\n  ".join(gone)


def test_the_ssr_pass_imports_neither_its_harness_nor_the_pipeline():
    """``renderer/ssr/`` (the pass) imports nothing from ``renderer.ssr_harness`` (its tests'
    and benchmarks' harness) or ``renderer.pipeline`` (which runs it): the harness and the
    pipeline depend on the pass, never the other way round."""
    graph = import_graph()
    ssr = {m for m in graph if m == "renderer.ssr" or m.startswith("renderer.ssr.")}
    assert "renderer.ssr.pass_" in ssr and "renderer.ssr_harness" in graph
    bad = {m: sorted(t for t in graph[m] if t == "renderer.pipeline"
                     or t == "renderer.ssr_harness" or t.startswith("renderer.ssr_harness."))
           for m in sorted(ssr)}
    assert not {m: t for m, t in bad.items() if t}


def test_a_command_imports_its_own_module_only_and_help_lists_them_all():
    """Every ``ssgi`` run had imported all eight command modules (the method registry for
    their help, Dask's options, the benchmarks) before parsing its own arguments."""
    code = ("import sys, ssgi; before = {m for m in sys.modules if m.endswith('_cmd')}; "
            "ssgi.cli.get_command(None, 'check'); "
            "print(sorted(before), sorted(m for m in sys.modules if m.endswith('_cmd')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=REPO, check=True).stdout.split("] [")
    assert out == ["[", "'ssgi.check_cmd']\n"], out
    import ssgi

    listed = subprocess.run([sys.executable, "-c", "from ssgi import main; main()", "--help"],
                            capture_output=True, text=True, cwd=REPO)
    assert listed.returncode == 0, listed.stderr
    names = sorted(ssgi.COMMANDS.values())
    assert len(names) == 8 and all(f"\n  {n} " in listed.stdout for n in names), listed.stdout


# --- constants shared by Python and GLSL ------------------------------------------------------

def glsl_files() -> list[Path]:
    files = sorted(p for p in (REPO / "renderer").rglob("*") if p.suffix in GLSL_SUFFIXES)
    assert len(files) > 10, files
    return files


def code(text: str) -> str:
    """GLSL without comments (line structure kept)."""
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def python_module_constants() -> set[str]:
    """Names assigned at module level anywhere under renderer/ (``X = 1``, ``X, Y = 1, 2``)."""
    names = set()
    for path in (REPO / "renderer").rglob("*.py"):
        for node in ast.parse(path.read_text()).body:
            targets = node.targets if isinstance(node, ast.Assign) else (
                [node.target] if isinstance(node, ast.AnnAssign) else [])
            for t in targets:
                names.update(n.id for n in ast.walk(t) if isinstance(n, ast.Name))
    return names


def test_glsl_bindings_and_local_sizes_are_injected_macros():
    """Every ``layout(... binding = N ...)`` and ``local_size_x|y|z = N`` in every GLSL file
    under renderer/ names a macro, never a digit literal; no GLSL file ``#define``s that macro
    itself, and a module-level Python constant of that name exists under renderer/ (the one
    definition, passed in through ``renderer.glsl``'s defines)."""
    defined_in_glsl = {n for p in glsl_files() for n in _DEFINE.findall(code(p.read_text()))}
    constants = python_module_constants()
    bad, seen = [], 0
    for path in glsl_files():
        for lineno, line in enumerate(code(path.read_text()).splitlines(), 1):
            for layout in _LAYOUT.findall(line):
                for key, value in _QUALIFIER.findall(layout):
                    seen += 1
                    where = f"{path.relative_to(REPO)}:{lineno}: {key} = {value}"
                    if not _IDENT.match(value):
                        bad.append(f"{where} (a literal; define it in Python and inject it)")
                    elif value in defined_in_glsl:
                        bad.append(f"{where} (#defined in GLSL; define it in Python)")
                    elif value not in constants:
                        bad.append(f"{where} (no module-level Python constant of that name)")
    assert seen > 20
    assert not bad, "\n".join(bad)


def test_no_glsl_file_writes_the_1e30_sentinel():
    """``1e30`` (the tracers' finite infinity, ``renderer.ssr.tracers.SSR_BIG``) is written in
    Python only: no GLSL file under renderer/ contains ``1e30`` or ``1.0e30`` (comments
    included)."""
    assert _BIG.search("x = 1e30;") and _BIG.search("1.0e+30") and not _BIG.search("1e-30")
    hits = [f"{p.relative_to(REPO)}:{i}: {line.strip()}" for p in glsl_files()
            for i, line in enumerate(p.read_text().splitlines(), 1) if _BIG.search(line)]
    assert not hits, "\n".join(hits)


def test_lobe_bits_appear_in_glsl_only_as_macros():
    """The lobe bits of the G-buffer's ``material.y`` (``renderer.frame.LOBE_DIFFUSE`` and
    ``LOBE_GLOSSY``) reach GLSL only through ``renderer.frame.defines()``: no GLSL file defines a
    ``LOBE_*`` macro, no GLSL line that handles lobes (``lobes``, ``mat.y``, ``LOBE_``) masks with
    an integer literal, and the SSR pass's glossy test uses ``LOBE_GLOSSY``. Python does not test
    the material channel against a literal bit either (it uses the constants)."""
    defs = renderer_frame.defines()
    assert defs["LOBE_DIFFUSE"] == renderer_frame.LOBE_DIFFUSE
    assert defs["LOBE_GLOSSY"] == renderer_frame.LOBE_GLOSSY
    assert _BIT_LITERAL.search("(lobes & 2)") and _BIT_LITERAL.search("2u & x")
    assert not _BIT_LITERAL.search("(lobes & LOBE_GLOSSY) != 0 && x")
    lobe_line = re.compile(r"\blobes?\b|\bmat\.y\b|\bLOBE_", re.I)
    bad, users = [], 0
    for path in glsl_files():
        text = code(path.read_text())
        bad += [f"{path.relative_to(REPO)}: #define {n}" for n in _DEFINE.findall(text)
                if n.startswith("LOBE_")]
        for i, line in enumerate(text.splitlines(), 1):
            if lobe_line.search(line):
                users += "LOBE_" in line
                if _BIT_LITERAL.search(line):
                    bad.append(f"{path.relative_to(REPO)}:{i}: {line.strip()}")
    assert users >= 3  # the G-buffer writes them, SSDO and SSR test them
    assert not bad, "\n".join(bad)
    assert re.search(r"lobes\s*&\s*LOBE_GLOSSY", code((REPO / "renderer/ssr/ssr.comp").read_text()))
    py_bad = [f"{p.relative_to(REPO)}:{i}: {line.strip()}"
              for pkg in (*FIRST_PARTY, "tests") for p in sorted((REPO / pkg).rglob("*.py"))
              if p != Path(__file__).resolve()
              for i, line in enumerate(p.read_text().splitlines(), 1)
              if re.search(r"material|lobe", line, re.I) and _BIT_LITERAL.search(line)]
    assert not py_bad, "\n".join(py_bad)


@pytest.mark.parametrize("module", ["renderer.ssr", "renderer.ssr_harness"])
def test_the_pass_exports_only_the_pass(module):
    """``renderer.ssr`` exports the pass (``SSRPass``, ``SETTINGS``, ``TRACERS``) and nothing of
    the harness; the harness's entry points are :mod:`renderer.ssr_harness`'s."""
    import importlib

    exported = set(importlib.import_module(module).__all__)
    if module == "renderer.ssr":
        assert exported == {"SSRPass", "SETTINGS", "TRACERS"}
    else:
        assert {"RayTracer", "trace_rays", "trace_view_rays", "fetch_stats", "benchmark"} <= exported
