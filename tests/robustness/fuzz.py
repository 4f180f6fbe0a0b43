"""The contract fuzzer: mutated scene files, reports, thresholds and command lines, and the
contract every ``ssgi`` run must keep whatever it is given.

Inputs (hypothesis strategies, :func:`cases`):

- the built-in scene files, each mutated 1-3 times: a number set to 0, -0, negative, tiny,
  huge, NaN, inf or not a number; an element deleted, duplicated, re-tagged, re-typed or
  nested 1-60 deep; children shuffled; names and ids made empty, long, non-ASCII or
  duplicated; a referenced file pointed at a directory, a device or nowhere; an
  ``<include>`` of itself; the bytes re-encoded (UTF-16, Latin-1, a BOM, invalid UTF-8, a
  NUL byte, truncation); the file named like a built-in scene, very long, or oddly;
- command lines of ``scenes``, ``render`` (16x16), ``reference`` (8x8, 4-8 spp, a temporary
  cache), ``compare``/``sweep`` (rarely: 8x8) and ``check`` with their numbers, names and
  paths mutated: outputs that are inputs, directories, below a file, too long;
- a real report and its proposed thresholds, mutated in their structure (a value replaced by
  null, a number, a string, a list or a table; a key deleted) or in their bytes.

The contract (:func:`violations`): the exit code is one of ``ALLOWED`` (0 ok, 1 failed, 2 bad
input: 3, out of resources, is a finding at these sizes, and so are 70, 130 and signals); at
most one stderr line that is not a warning (``ssgi: warning: ...``, one line each), exactly one
on exit 2; no traceback; ``--json`` output that parses on exit 0; no temporary or unreadable
image/JSON left anywhere; every input byte-identical afterwards (the case's files and the
built-in library); every cache entry written by the case complete, matching its key and free
of negative light or variance; every render written on exit 0 finite and non-negative (bent
normals aside): a value no light can have means a scene that should have been refused.

Cases run in a worker process (:mod:`tests.robustness.fuzz_worker`: the CLI's own crash
boundary, captured at the file-descriptor level) and, one in ``SUBPROCESS_SHARE``, as a real
``ssgi`` subprocess; a worker that dies or hangs is a finding and is restarted.
"""
from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from hypothesis import strategies as st

from scenes.registry import BUILTIN_DIR
from tests.helpers import REPO, run_ssgi

from .conftest import partial_files

ALLOWED = {0, 1, 2}
CASE_TIMEOUT = 120.0
SUBPROCESS_SHARE = 10  # one case in this many also runs as a real subprocess

SCENES = sorted(p.stem for p in BUILTIN_DIR.glob("*.xml"))
NUMBERS = ("0", "-0", "-1", "-3.5", "1e-30", "1e-45", "5e-324", "1e30", "3.4e38", "1e300",
           "1e9", "-1e9", "nan", "-nan", "inf", "-inf", "", " ", "abc", "0x10", "1,2", "1e",
           "+5", "1_000", "\u0663", "2147483648", "-2147483649", "99999999999999999999")
NUMERIC_ATTRS = ("value", "x", "y", "z", "angle", "origin", "target", "up")
TAGS = ("float", "integer", "rgb", "string", "boolean", "point", "vector", "spectrum",
        "transform", "bsdf", "shape", "emitter", "texture", "ref", "nonsense")
PLUGINS = ("diffuse", "conductor", "roughconductor", "plastic", "roughplastic", "twosided",
           "normalmap", "dielectric", "blendbsdf", "mask", "null", "obj", "ply", "rectangle",
           "cube", "sphere", "disk", "cylinder", "point", "spot", "directional", "area",
           "constant", "envmap", "perspective", "orthographic", "hdrfilm", "box", "gaussian",
           "independent", "path", "direct", "bitmap", "checkerboard", "", "x" * 300, "\u00e9")
NAMES = ("", " ", "a" * 1000, "\u00e9t\u00e9", "\U0001f600", "a\"b", "<&>", "white", "dup",
         "$spp", "-", "../x", "\x7f")
FILENAMES = ("missing.obj", ".", "/dev/null", "/dev/zero", "/proc/self/status", "meshes",
             "../../../etc/hostname", "", "textures/roughness_ramp.exr", "meshes/degenerate.obj")
STEMS = ("scene", "cornell", "ao-corner", "x" * 200, "x" * 251, "sc\u00e8ne \u00fc", "with space",
         "-dash", ".dot", "a;b", "\u4e2d\u6587")
RES = ("16", "16x16", "8x8", "1", "1x1", "0", "-1", "16384x1", "1x16385", "16x", "x16", "1e3",
       "16 x 16", "\uff11\uff16", "", "nan", "99999999999999999999", "3X5")
COMPONENTS = ("ao", "direct", "full", "indirect1", "all", "glow", "")
METHODS = ("direct", "ssao", "gtao", "ssdo", "ssgi", "ssr-linear", "ssr-hiz", "all") * 3 + (
    "nope", "", "/nonexistent/method")
SETTINGS = ("radius", "samples", "steps", "thickness_r", "bias", "seed", "blur", "rays",
            "thickness", "max_distance", "stride", "max_iterations", "slices", "estimator",
            "pyramid", "ssao.radius", "nope", "")
# The choices of the string settings (ssdo's estimator, ssr's pyramid), drawn beside numbers.
WORDS = ("direction", "quads", "rg", "Quads")


@dataclass
class Case:
    argv: list  # "{d}" stands for the case's folder
    files: dict = field(default_factory=dict)  # relative path -> bytes, written before the run
    label: str = ""
    subprocess: bool = False

    @property
    def wants_json(self) -> bool:
        return "--json" in self.argv or "--camera" in self.argv

    def inputs(self, d: Path) -> list[str]:
        """The case's files the command reads (its SCENE, --report, --thresholds, --baseline,
        --image): those must be byte-identical afterwards. A file named as an output may be
        replaced: that is what the user asked for."""
        named = [self.argv[1]] if len(self.argv) > 1 and self.argv[0] != "check" else []
        named += [b for a, b in zip(self.argv, self.argv[1:])
                  if a in ("--report", "--thresholds", "--baseline", "--image")]
        rel = [a[len("{d}/"):] for a in named if a.startswith("{d}/")]
        return sorted(n for n in set(rel) if (d / n).is_file())


# -- scene files ---------------------------------------------------------------------------

def _num(draw, old: str) -> str:
    parts = [p.strip() for p in old.split(",")]
    new = draw(st.sampled_from(NUMBERS) | st.floats(allow_nan=True).map(repr))
    if len(parts) > 1 and draw(st.booleans()):
        parts[draw(st.integers(0, len(parts) - 1))] = new
        return ", ".join(parts)
    return new


def _elements(root):
    return [e for e in root.iter() if e is not root]


def _parent_map(root):
    return {c: p for p in root.iter() for c in p}


@st.composite
def mutated_scene(draw):
    """(stem, bytes, label) of a built-in scene file after 1-3 mutations."""
    base = draw(st.sampled_from(SCENES))
    root = ET.parse(BUILTIN_DIR / f"{base}.xml").getroot()
    ops = draw(st.lists(st.sampled_from(("number",) * 6 + ("emitter",) * 2 + (
        "delete", "duplicate", "shuffle", "nest", "retag", "type", "name", "filename",
        "include")), min_size=1, max_size=3))
    for op in ops:
        elems = _elements(root)
        parents = _parent_map(root)
        if not elems:
            break
        if op == "number":
            cands = [(e, a) for e in elems for a in NUMERIC_ATTRS if a in e.attrib]
            if not cands:
                continue
            e, a = draw(st.sampled_from(cands))
            e.set(a, _num(draw, e.get(a)))
        elif op == "delete":
            e = draw(st.sampled_from(elems))
            parents[e].remove(e)
        elif op == "duplicate":
            e = draw(st.sampled_from(elems))
            p = parents[e]
            p.insert(list(p).index(e), ET.fromstring(ET.tostring(e)))
        elif op == "shuffle":
            p = draw(st.sampled_from([root] + [e for e in elems if len(e)]))
            kids = list(p)
            order = draw(st.permutations(range(len(kids))))
            for k in kids:
                p.remove(k)
            p.extend(kids[i] for i in order)
        elif op == "nest":
            target = draw(st.sampled_from([e for e in elems if e.tag in ("bsdf", "shape",
                                                                          "ref")] or elems))
            depth = draw(st.integers(1, 60))
            wrapper = draw(st.sampled_from(("bsdf:twosided", "bsdf:normalmap", "shape:sphere",
                                            "transform:", "emitter:area")))
            tag, _, kind = wrapper.partition(":")
            node, p = target, parents[target]
            i = list(p).index(node)
            p.remove(node)
            for _ in range(depth):
                w = ET.Element(tag, {"type": kind} if kind else {"name": "to_world"})
                w.append(node)
                node = w
            p.insert(i, node)
        elif op == "retag":
            e = draw(st.sampled_from(elems))
            e.tag = draw(st.sampled_from(TAGS))
        elif op == "type":
            cands = [e for e in elems if "type" in e.attrib] or elems
            draw(st.sampled_from(cands)).set("type", draw(st.sampled_from(PLUGINS)))
        elif op == "name":
            cands = [(e, a) for e in elems for a in ("id", "name") if a in e.attrib]
            if not cands:
                continue
            e, a = draw(st.sampled_from(cands))
            e.set(a, draw(st.sampled_from(NAMES)))
        elif op == "filename":
            shape = ET.SubElement(root, "shape", {"type": draw(st.sampled_from(("obj", "ply")))})
            ET.SubElement(shape, "string", {"name": "filename",
                                            "value": draw(st.sampled_from(FILENAMES))})
        elif op == "include":
            ET.SubElement(root, "include", {"filename": draw(st.sampled_from(
                ("{self}", "missing.xml", ".", "/dev/null")))})
        elif op == "emitter":
            em = ET.SubElement(root, "emitter", {"type": draw(st.sampled_from(
                ("point", "spot", "directional", "constant")))})
            name = "radiance" if em.get("type") == "constant" else (
                "irradiance" if em.get("type") == "directional" else "intensity")
            ET.SubElement(em, "rgb", {"name": name, "value": _num(draw, "1, 1, 1")})
    stem = draw(st.sampled_from((base,) + STEMS))
    text = ET.tostring(root, encoding="unicode").replace("{self}", f"{stem}.xml")
    data, enc = _encode(draw, text)
    return stem, data, f"{base} {'+'.join(ops)} {enc}"


def _encode(draw, text: str) -> tuple[bytes, str]:
    enc = draw(st.sampled_from(("utf-8",) * 6 + ("utf-16", "latin-1", "bom", "invalid-utf8",
                                                 "nul", "truncated", "crlf")))
    if enc == "utf-16":
        return ('<?xml version="1.0" encoding="UTF-16"?>' + text).encode("utf-16"), enc
    if enc == "latin-1":
        return ('<?xml version="1.0" encoding="ISO-8859-1"?>'
                + text.replace("scene version", "scene id=\"\u00e9\" version", 1)
                ).encode("latin-1", "replace"), enc
    if enc == "bom":
        return b"\xef\xbb\xbf" + text.encode(), enc
    data = text.encode()
    if enc == "invalid-utf8":
        i = draw(st.integers(0, len(data)))
        return data[:i] + b"\xff\xfe\xc3" + data[i:], enc
    if enc == "nul":
        i = draw(st.integers(0, len(data)))
        return data[:i] + b"\0" + data[i:], enc
    if enc == "truncated":
        return data[:draw(st.integers(0, max(0, len(data) - 1)))], enc
    if enc == "crlf":
        return data.replace(b"\n", b"\r\n"), enc
    return data, enc


# -- command lines -------------------------------------------------------------------------

def _maybe(draw, *args, p=0.3):
    return list(args) if draw(st.floats(0, 1)) < p else []


def _value(draw):
    return draw(st.sampled_from(NUMBERS) | st.integers(-10, 100).map(str)
                | st.sampled_from(WORDS))


def _out_path(draw, default: str, inputs: list[str]) -> str:
    return draw(st.sampled_from([default] * 4 + ["{d}", "{d}/a_file", "{d}/a_file/x",
                                                 "{d}/" + "y" * 300, "/proc/ssgi-fuzz"]
                                + inputs))


@st.composite
def scene_case(draw):
    """A command on a mutated scene file."""
    stem, data, label = draw(mutated_scene())
    scene = f"{{d}}/{stem}.xml"
    command = draw(st.sampled_from(("scenes", "scenes", "render", "render", "reference")))
    if command == "scenes":
        argv = ["scenes", scene, *draw(st.sampled_from((["--json"], [], ["--camera"])))]
        argv += _maybe(draw, "--res", draw(st.sampled_from(RES)), p=0.2)
    elif command == "render":
        argv = ["render", scene, "--res", "16x16", "--out", "{d}/out",
                *_maybe(draw, "--method", draw(st.sampled_from(METHODS)), p=0.4), "--json"]
    else:
        argv = ["reference", scene, "--res", "8x8", "--spp", "4", "--passes", "2",
                "--component", draw(st.sampled_from(("ao", "direct", "ao", "direct",
                                                     "indirect1"))),
                *_maybe(draw, "--footprint", "area", p=0.5), "--json"]
    return Case(argv, {f"{stem}.xml": data}, f"{command} on {label}")


@st.composite
def argument_case(draw):
    """A built-in scene (or a plain copy of one) with the command's arguments mutated."""
    scene = draw(st.sampled_from(("cornell", "ao-corner", "mirror-floor", "furnace",
                                  "{d}/cornell.xml", "{d}/copy.xml", "{d}", "{d}/a_file",
                                  "no-such-scene", "")))
    files = {"cornell.xml": (BUILTIN_DIR / "cornell.xml").read_bytes(),
             "copy.xml": (BUILTIN_DIR / "ao-corner.xml").read_bytes()}
    inputs = ["{d}/cornell.xml", "{d}/copy.xml", "{d}/a_file"]
    command = draw(st.sampled_from(("scenes", "render", "render", "reference", "reference",
                                    "compare", "sweep")))
    settings, params = [], []  # method settings; scene <default> parameters
    for _ in range(draw(st.integers(0, 3))):
        method_setting = draw(st.booleans())
        key = draw(st.sampled_from(SETTINGS if method_setting else
                                   ("light_y", "spp", "max_depth", "d", "nope", "")))
        item = f"{key}={_value(draw)}" if draw(st.integers(0, 9)) else key
        (settings if method_setting else params).append(item)
    # what each command calls them: render/compare --set and --scene-set; scenes/reference --set
    sets = [a for v in settings for a in ("--set", v)] + \
        [a for v in params for a in ("--scene-set", v)]
    scene_sets = [a for v in params for a in ("--set", v)]
    res = draw(st.sampled_from(RES)) if draw(st.integers(0, 2)) == 0 else "16"
    if command == "scenes":
        argv = ["scenes", scene, "--json", "--res", res, *scene_sets]
    elif command == "render":
        argv = ["render", scene, "--res", res, *sets,
                "--out", _out_path(draw, "{d}/out", inputs),
                *_maybe(draw, "--method", draw(st.sampled_from(METHODS)))]
    elif command == "reference":
        argv = ["reference", scene, "--res", draw(st.sampled_from(("8", "8x8", "4x2") + RES)),
                "--component", draw(st.sampled_from(COMPONENTS[:2] * 3 + COMPONENTS)),
                "--spp", draw(st.sampled_from(("4", "4", "8", "0", "-1", "1048577", "x"))),
                *_maybe(draw, "--passes", draw(st.sampled_from(("2", "0", "1", "1025", "x")))),
                *_maybe(draw, "--seed", draw(st.sampled_from(("1", "-1", "18446744073709551616",
                                                              "x")))),
                *_maybe(draw, "--radius", _value(draw)),
                *_maybe(draw, "--footprint", draw(st.sampled_from(("centre", "area", "middle")))),
                *_maybe(draw, "--cache-dir", draw(st.sampled_from(("{d}/c2", "{d}/a_file",
                                                                   "{d}/a_file/c", "{d}")))),
                *scene_sets, "--json"]
    elif command == "compare":
        argv = ["compare", scene, "--method", draw(st.sampled_from(METHODS)), "--res", "8",
                "--spp", "8", *sets, "--out", _out_path(draw, "{d}/cmp", inputs), "--json"]
    else:
        argv = ["sweep", scene, "--method", draw(st.sampled_from(("ssao", "ssdo", "nope"))),
                "--param", draw(st.sampled_from(("radius=0.2,0.4", "samples=4", "radius=",
                                                 "nope=1", "radius=nan,1"))),
                "--res", "8", "--spp", "8", "--no-mitsuba", "--repeats", "1",
                *_maybe(draw, "--out", _out_path(draw, "{d}/s.json", inputs), p=0.7), "--json"]
    return Case(argv, files, f"{command} arguments")


JSON_VALUES = (None, 0, -1, 1e308, "x", "inf", "nan", [], {}, [1, 2, 3], {"a": 1}, True,
               [[[[[[[]]]]]]])


def _json_paths(obj, path=()):
    yield path
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _json_paths(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _json_paths(v, path + (i,))


def _mutate_json(draw, obj):
    """1-3 values somewhere in ``obj`` replaced by one of ``JSON_VALUES``, or deleted."""
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _json_paths(obj) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = obj
        for k in path[:-1]:
            parent = parent[k]
        key = path[-1]
        if isinstance(parent, dict) and draw(st.integers(0, 4)) == 0:
            del parent[key]
        else:
            parent[key] = json.loads(json.dumps(draw(st.sampled_from(JSON_VALUES))))
    return obj


@st.composite
def check_case(draw, base: dict):
    """``ssgi check`` on a mutated report and/or thresholds file, with mutated paths."""
    report = json.loads(base["report"])
    bounds = base["thresholds"]
    what = draw(st.sampled_from(("report", "report", "thresholds", "both", "bytes", "none")))
    if what in ("report", "both"):
        report = _mutate_json(draw, report)
    report_text = json.dumps(report)
    if what == "bytes":
        raw, _ = _encode(draw, report_text)
        report_bytes = raw
    else:
        report_bytes = report_text.encode()
    if what in ("thresholds", "both"):
        lines = bounds.splitlines()
        i = draw(st.integers(0, len(lines) - 1))
        key = lines[i].split("=")[0].strip() if "=" in lines[i] else None
        replacement = draw(st.sampled_from(("nan", "-1", "1e309", "[1, 2]", "{}", '"x"',
                                            "true", "", "0", "1e-300", "[[bound]]")))
        lines[i] = f"{key} = {replacement}" if key else replacement
        bounds = "\n".join(lines) + "\n"
    if draw(st.integers(0, 5)) == 0:
        bounds = bounds.replace('scene = "ao-corner"', 'scene = "base"')
    files = {"r.json": report_bytes, "t.toml": bounds.encode()}
    inputs = ["{d}/r.json", "{d}/t.toml"]
    argv = ["check", "--report", draw(st.sampled_from(["{d}/r.json"] * 5 + ["{d}", "{d}/none.json"])),
            *_maybe(draw, "--thresholds", draw(st.sampled_from(["{d}/t.toml"] * 3 + ["{d}"])),
                    p=0.7)]
    if draw(st.integers(0, 4)):
        argv += _maybe(draw, "--junit", _out_path(draw, "{d}/out/j.xml", inputs))
    else:
        argv += ["--propose", _out_path(draw, "{d}/out/p.toml", inputs)]
    argv += _maybe(draw, "--only-present") + _maybe(draw, "--allow-ungated")
    return Case(argv, files, f"check {what}")


def cases(base: dict):
    return st.builds(lambda case, sub: _with(case, sub),
                     st.one_of(scene_case(), scene_case(), argument_case(), check_case(base)),
                     st.integers(0, SUBPROCESS_SHARE - 1).map(lambda i: i == 0))


def _with(case: Case, sub: bool) -> Case:
    case.subprocess = sub
    return case


# -- running a case and judging it ---------------------------------------------------------

class Worker:
    """One :mod:`tests.robustness.fuzz_worker` process, restarted when a case kills it."""

    def __init__(self):
        self.proc = None

    def start(self):
        r, w = os.pipe()
        env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
        self.proc = subprocess.Popen([sys.executable, "-m", "tests.robustness.fuzz_worker", str(w)],
                                     cwd=REPO, env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                     pass_fds=(w,), text=True)
        os.close(w)
        self.answers = os.fdopen(r, "r")

    def run(self, argv, env, cwd) -> dict:
        import select

        if self.proc is None or self.proc.poll() is not None:
            self.start()
        self.proc.stdin.write(json.dumps({"argv": argv, "env": env, "cwd": str(cwd)}) + "\n")
        self.proc.stdin.flush()
        ready, _, _ = select.select([self.answers], [], [], CASE_TIMEOUT)
        line = self.answers.readline() if ready else ""
        if not line:
            died = self.proc.poll()
            self.stop()
            return {"code": f"worker {'hung' if died is None else f'died ({died})'}",
                    "stdout": "", "stderr": ""}
        return json.loads(line)

    def stop(self):
        if self.proc is not None:
            if self.proc.poll() is None:
                self.proc.kill()
            self.proc.wait()
            self.answers.close()
            self.proc = None


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(folder: Path) -> dict:
    return {str(p.relative_to(folder)): _digest(p) for p in sorted(folder.rglob("*"))
            if p.is_file()}


LIBRARY = _tree(BUILTIN_DIR)


def prepare(case: Case, d: Path) -> list[str]:
    """Write the case's files (and the library's meshes/ and textures/ beside them) into
    ``d``; the argv with ``{d}`` filled in."""
    d.mkdir(parents=True, exist_ok=True)
    (d / "a_file").write_text("a regular file: nothing can be created below it\n")
    for sub in ("meshes", "textures"):
        if not (d / sub).exists():
            (d / sub).symlink_to(BUILTIN_DIR / sub)
    for name, data in case.files.items():
        (d / name).write_bytes(data)
    return [a.replace("{d}", str(d)) for a in case.argv]


def _entries(cache: Path) -> dict:
    return {p.name: p.stat().st_mtime_ns for p in (cache / "references").glob("[!.]*.exr")}


def violations(case: Case, result: dict, d: Path, cache: Path, before: dict,
               entries_before: dict) -> list[str]:
    from .conftest import valid_cache_entries

    bad = []
    code = result["code"]
    if code not in ALLOWED:
        bad.append(f"exit code {code!r} not in {sorted(ALLOWED)}")
    text = result["stdout"] + result["stderr"]
    if "Traceback" in text:
        bad.append("a traceback")
    lines = [ln for ln in result["stderr"].splitlines() if ln.strip()]
    others = [ln for ln in lines if not ln.startswith("ssgi: warning:")]
    if len(others) > 1:
        bad.append(f"{len(others)} stderr lines besides warnings")
    if code == 2 and len(others) != 1:
        bad.append("exit 2 without exactly one error line")
    if code == 0 and case.wants_json:
        try:
            json.loads(result["stdout"])
        except ValueError:
            bad.append("--json output is not JSON")
    given = set(case.files) | {"a_file"}  # broken on purpose, or not an image at all
    left = partial_files(d, cache, ignore=tuple(Path(n).name for n in given))
    if left:
        bad.append(f"partial files: {left[:3]}")
    after = {n: _digest(d / n) for n in before if (d / n).is_file()}
    changed = sorted(n for n in before if after.get(n) != before[n])
    if changed:
        bad.append(f"inputs changed: {changed}")
    if _tree(BUILTIN_DIR) != LIBRARY:
        bad.append("the built-in library changed")
    try:
        fresh = [cache / "references" / n for n, t in _entries(cache).items()
                 if entries_before.get(n) != t]
        if fresh:
            entries = valid_cache_entries(cache)
            assert all(p.stem in entries for p in fresh)
            bad += [f"{p.name}: {why}" for p in fresh if (why := _impossible_reference(p))]
    except Exception as exc:  # noqa: BLE001 - any failure to read an entry is the finding
        bad.append(f"cache invalid: {type(exc).__name__}: {' '.join(str(exc).split())[:200]}")
    if code == 0:
        bad += [f"{p.name}: {why}" for p in sorted((d / "out").glob("*.exr"))
                if (why := _impossible_render(p))]
    return bad


def _impossible_reference(path: Path) -> str | None:
    """Light and AO are never negative, variances never: an entry holding such values was
    made from a scene that should have been refused (a negative intensity, say)."""
    import numpy as np

    from groundtruth import exr
    from groundtruth.reference import META_FIELDS

    means, variances, _ = exr.read(path, META_FIELDS)
    for name, image in list(means.items()) + [(f"variance.{k}", v) for k, v in variances.items()]:
        if float(np.min(image)) < 0:
            return f"layer {name} holds negative values ({float(np.min(image)):.3g})"
    return None


def _impossible_render(path: Path) -> str | None:
    """A render written on exit 0 is finite, and non-negative but for its bent normals."""
    import numpy as np
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(str(path))
    names = list(inp.spec().channelnames)
    pixels = np.asarray(inp.read_image(0, 0, 0, len(names), "float"))
    inp.close()
    pixels = pixels.reshape(-1, len(names))
    for i, name in enumerate(names):
        column = pixels[:, i]
        if not np.isfinite(column).all():
            return f"channel {name} is not finite"
        if not name.startswith("bent_normal") and float(column.min()) < 0:
            return f"channel {name} holds negative values ({float(column.min()):.3g})"
    return None


def run_case(case: Case, worker: Worker, d: Path, cache: Path) -> tuple[dict, list[str]]:
    argv = prepare(case, d)
    before = {n: _digest(d / n) for n in case.inputs(d)}
    env = {"SSGI_CACHE_DIR": str(cache)}
    entries = _entries(cache) if (cache / "references").is_dir() else {}
    if case.subprocess:
        r = run_ssgi(*argv, env=env, timeout=CASE_TIMEOUT, cwd=d)
        result = {"code": r.code, "stdout": r.stdout, "stderr": r.stderr}
    else:
        result = worker.run(argv, env, d)
    return result, violations(case, result, d, cache, before, entries)


def make_base(folder: Path, cache: Path) -> dict:
    """A real report (ao-corner, SSAO and direct, 16x16) and the bounds it proposes."""
    env = {"SSGI_CACHE_DIR": str(cache)}
    out = folder / "base-report"
    r = run_ssgi("report", "ao-corner", "--res", "16", "--spp", "8", "--method", "ssao",
                 "--method", "direct", "--out", str(out), env=env)
    assert r.code == 0, r.stderr
    p = run_ssgi("check", "--report", str(out / "report.json"), "--propose",
                 str(folder / "base.toml"), env=env)
    assert p.code == 0, p.stderr
    return {"report": (out / "report.json").read_text(),
            "thresholds": (folder / "base.toml").read_text()}
