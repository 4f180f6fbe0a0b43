"""CI gates: per scene x method x metric bounds, each with a written reason.

File format (TOML)::

    version = 1
    [[bound]]
    scene = "cornell"          # a built-in scene (or a scene present in the report)
    method = "ssdo"
    metric = "relmse"          # a name from metrics.METRICS
    against = "visible"        # optional: "reference" (default); "visible", the part of the
                               # reference a screen-space method could see; or "screen", the
                               # screen-bound layer of the error budget (the algorithm's own error)
    max = 0.12                 # or min = ... for higher-is-better metrics (psnr, ssim)
    reason = "measured 0.081 (ssgi compare cornell --method ssdo); 1.5x margin"
    scene_hash = "..."         # optional: only the scene of this content hash (ssgi scenes
                               # FILE --json: XML, referenced files, parameters, film size)

Which comparisons a bound judges (:func:`matches`): its scene and method, and the scene's
identity. A bound with ``scene_hash`` judges only that content at that film size (``ssgi check
--propose`` writes one for every scene that is not a built-in one). A bound without it that
names a built-in scene judges only the built-in scene's own file (at any film size): a user's
file that happens to be called ``cornell.xml`` is another scene, and the library's cornell
bounds match nothing in its report. A bound naming a user's scene without a hash judges that
name.

A bound is judged on the metric's value; it also fails when the reference's noise floor (times
``NOISE_MARGIN``) reaches the bound, since a result can never be judged below its floor.
A bound that no output could fail (a relmse or |mean_bias| ``max`` of 1 or more, which an
all-black output passes; a FLIP ``max`` of 1 or more) is refused when the file is read.

Beside the bounds, the gate judges itself: every comparison's bounds must fail each of the
broken outputs the report measured for it (:mod:`reports.nulls`).
"""
from __future__ import annotations

import functools
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

import metrics
from scenes.registry import names as scene_names

from scenes.errors import TOO_DEEP, TOO_MANY_DIGITS

from .schema import ReportError, finite, find, read_user_file

THRESHOLDS_VERSION = 1
NOISE_MARGIN = 2.0  # a bound must sit at least this many noise floors above zero error
DEFAULT_FILE = Path(__file__).parent / "thresholds.toml"
_KEYS = {"scene", "method", "metric", "against", "max", "min", "reason", "scene_hash"}
_TOP_KEYS = {"version", "bound"}
AGAINST = ("reference", "visible", "screen")
_HEX64 = re.compile(r"[0-9a-f]{64}")


@dataclass(frozen=True)
class Bound:
    scene: str
    method: str
    metric: str
    reason: str
    max: float | None = None
    min: float | None = None
    against: str = "reference"
    scene_hash: str | None = None

    @property
    def label(self) -> str:
        op = f"<= {self.max:g}" if self.max is not None else f">= {self.min:g}"
        vs = f" vs {self.against}" if self.against != "reference" else ""
        return f"{self.scene} {self.method} {self.metric}{vs} {op}"


def _known(report: dict | None) -> tuple[set, set]:
    """(scenes, methods) a bound may name: the library's and the registry's, and those the
    report holds (a user's scene or method)."""
    from renderer import registry

    held = [c for c in (report or {}).get("comparisons", []) if isinstance(c, dict)]
    return (set(scene_names()) | {c.get("scene") for c in held},
            set(registry.names()) | {c.get("method") for c in held})


def unknown(bounds: list[Bound], report: dict) -> list[Bound]:
    """The bounds whose scene or method neither the library nor ``report`` holds (a user's
    scene or method that this report leaves out, or a misspelt name)."""
    scenes, methods = _known(report)
    return [b for b in bounds if b.scene not in scenes or b.method not in methods]


def load(path: Path, report: dict | None = None, *, check_names: bool = True) -> list[Bound]:
    """The bounds of ``path``. Their scenes and methods must be known: the library's and the
    registry's, or (given the ``report`` they judge) ones the report holds, such as a user's
    scene or method (``check_names=False``: not checked, when the report could not be read and
    the file's own errors come first)."""
    path = Path(path)
    known_scenes, known_methods = _known(report)
    text = read_user_file(path, "thresholds file")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ReportError(f"{path}: malformed TOML: {exc}") from None
    except ValueError:  # an integer of more digits than Python converts
        raise ReportError(f"{path}: {TOO_MANY_DIGITS}") from None
    except RecursionError:
        raise ReportError(f"{path}: {TOO_DEEP}") from None
    if data.get("version") != THRESHOLDS_VERSION or isinstance(data.get("version"), bool):
        got = f"got {data['version']!r}" if "version" in data else "it has none"
        raise ReportError(f"{path}: version must be {THRESHOLDS_VERSION} (`version = "
                          f"{THRESHOLDS_VERSION}` at the top); {got}")
    extra = set(data) - _TOP_KEYS
    if extra:
        raise ReportError(f"{path}: unknown top-level key {sorted(extra)[0]!r} (known: "
                          f"{', '.join(sorted(_TOP_KEYS))})")
    rows = data.get("bound", [])
    if not isinstance(rows, list):
        raise ReportError(f"{path}: 'bound' must be an array of tables ([[bound]] entries); "
                          f"got a {type(rows).__name__}")
    bounds = []
    for i, b in enumerate(rows, 1):
        where = f"{path}: bound {i}"
        if not isinstance(b, dict):
            raise ReportError(f"{where} must be a table ([[bound]] with scene, method, metric, "
                              f"max or min and reason); got {b!r:.40}")
        extra = set(b) - _KEYS
        if extra:
            raise ReportError(f"{where}: unknown key {sorted(extra)[0]!r} (known: {', '.join(sorted(_KEYS))})")
        for key in ("scene", "method", "metric", "reason"):
            if not isinstance(b.get(key), str) or not b[key].strip():
                raise ReportError(f"{where}: {key!r} must be a non-empty string")
            if not b[key].isprintable():
                # each goes into one-line messages and into JUnit XML, where a control
                # character makes the file unreadable
                raise ReportError(f"{where}: {key!r} must be printable text on one line (no "
                                  f"control or format characters); got {b[key]!r:.80}")
        if check_names and b["scene"] not in known_scenes:
            raise ReportError(f"{where}: unknown scene {b['scene']!r}")
        if check_names and b["method"] not in known_methods:
            raise ReportError(f"{where}: unknown method {b['method']!r} (known: "
                              f"{', '.join(sorted(m for m in known_methods if m))})")
        if b["metric"] not in metrics.METRICS:
            raise ReportError(f"{where}: unknown metric {b['metric']!r} "
                              f"(known: {', '.join(metrics.METRICS)})")
        scene_hash = b.get("scene_hash")
        if scene_hash is not None and not (isinstance(scene_hash, str)
                                           and _HEX64.fullmatch(scene_hash)):
            raise ReportError(f"{where}: 'scene_hash' must be 64 hexadecimal digits (ssgi scenes "
                              f"FILE --json shows it); got {scene_hash!r:.80}")
        against = b.get("against", "reference")
        if not isinstance(against, str) or against not in AGAINST:
            raise ReportError(f"{where}: 'against' must be one of {', '.join(AGAINST)}; "
                              f"got {against!r}")
        lower = metrics.LOWER_IS_BETTER[b["metric"]]
        want = "max" if lower else "min"
        if want not in b or ("min" if lower else "max") in b:
            raise ReportError(f"{where}: metric {b['metric']!r} takes {want!r} "
                              f"({'lower' if lower else 'higher'} is better)")
        value = b[want]
        if not finite(value):
            raise ReportError(f"{where}: {want} must be a finite number; got {value!r}")
        problem = metrics.bound_problem(b["metric"], want, float(value))
        if problem:
            raise ReportError(f"{where} ({b['scene']} {b['method']}): {problem}")
        bounds.append(Bound(scene=b["scene"], method=b["method"], metric=b["metric"],
                            reason=b["reason"], against=against, scene_hash=scene_hash,
                            **{want: float(value)}))
    if not bounds:
        raise ReportError(f"{path}: no [[bound]] entries")
    return bounds


@dataclass
class Outcome:
    bound: Bound | None
    passed: bool
    value: float | None
    message: str
    missing: bool = False  # the report has no comparison for the bound's scene x method
    other_scene: bool = False  # ... it has one, of a scene of the same name but other content
    blind: bool = False  # a broken output no measured metric can tell from the method
    pair: tuple[str, str] | None = None  # (scene, method); the bound's when there is one

    def __post_init__(self):
        if self.pair is None and self.bound is not None:
            self.pair = (self.bound.scene, self.bound.method)


def metrics_of(record: dict, against: str) -> list[dict]:
    if against == "visible":
        return (record.get("visible") or {}).get("metrics", [])
    if against == "screen":
        return (record.get("budget") or {}).get("algorithm_metrics", [])
    return record["metrics"]


def undefined_of(record: dict, against: str) -> dict:
    """{metric: why it is undefined against that layer} (a layer without light has no mean
    bias); empty for records written before the layers kept their reasons."""
    if against == "visible":
        table = (record.get("visible") or {}).get("undefined_metrics")
    elif against == "screen":
        table = (record.get("budget") or {}).get("undefined_algorithm_metrics")
    else:
        table = record.get("undefined_metrics")
    return table if isinstance(table, dict) else {}


def present_scenes(report: dict) -> set[str]:
    return {c["scene"] for c in report["comparisons"]}


@functools.lru_cache(maxsize=256)
def _builtin_hash(name: str, resolution: tuple) -> str | None:
    from scenes import registry
    from scenes.source import content_hash

    info = registry.get(name)
    try:
        return content_hash(info.path, {}, resolution)  # at its defaults (is_builtin)
    except Exception:  # noqa: BLE001 - a library file that cannot be hashed matches nothing
        return None


def is_builtin(record: dict) -> bool:
    """Whether ``record`` compares a built-in scene: its name is the library's, it sets none
    of the scene's parameters (the library's bounds were measured at its defaults: a report
    of offscreen-pan with --scene-set pan=30 had been judged by them), and its content hash
    is the library file's at the record's film size (a record without a hash, made by hand,
    is taken by its name)."""
    from scenes import registry

    if registry.get(record.get("scene")) is None:
        return False
    if record.get("scene_params"):
        return False
    if record.get("scene_hash") is None:
        return True
    res = record.get("resolution")
    if not (isinstance(res, list) and len(res) == 2):
        return False
    return _builtin_hash(record["scene"], (int(res[0]), int(res[1]))) == record["scene_hash"]


def matches(b: Bound, record: dict) -> bool:
    """Whether bound ``b`` judges ``record`` (see the module docstring: name, method and the
    scene's identity)."""
    from scenes import registry

    if record.get("scene") != b.scene or record.get("method") != b.method:
        return False
    if b.scene_hash is not None:
        return record.get("scene_hash") == b.scene_hash
    return registry.get(b.scene) is None or is_builtin(record)


def judged_record(b: Bound, report: dict) -> dict | None:
    rec = find(report, b.scene, b.method)
    return rec if rec is not None and matches(b, rec) else None


def judge(bounds: list[Bound], report: dict, *, black_must_fail: bool = False) -> list[Outcome]:
    """One outcome per bound. ``black_must_fail`` (the gate, ``ssgi check``): a bound that the
    comparison's all-black output passes fails too, where the report measured black by the
    bound's metric (:func:`black_value`); a test's own assertion on a value
    (``ssgi_compare.require``) is judged by the value alone."""
    outcomes = []
    for b in bounds:
        rec = find(report, b.scene, b.method)
        if rec is not None and not matches(b, rec):
            why = ("another content hash" if b.scene_hash is not None else
                   "not the built-in scene (its content hash differs)")
            outcomes.append(Outcome(b, False, None, f"{b.label}: the report's {b.scene} is "
                                    f"{why}", missing=True, other_scene=True))
            continue
        if rec is None:
            outcomes.append(Outcome(b, False, None, f"{b.label}: not in the report", missing=True))
            continue
        if rec.get("not_judged"):
            outcomes.append(Outcome(b, False, None, f"{b.label}: the comparison was not judged "
                                    f"({rec['not_judged']})"))
            continue
        if rec.get("error"):  # failed, whatever numbers it kept (a knob value's NaN keeps them)
            outcomes.append(Outcome(b, False, None, f"{b.label}: the comparison failed "
                                                    f"({rec['error']})"))
            continue
        m = next((x for x in metrics_of(rec, b.against) if x["name"] == b.metric), None)
        if m is None:
            # Not a stale report: the method's records hold no such metric (an AO method has
            # no screen-bound layer, a report measures no psnr unless its scene asks for it)
            held = [x["name"] for x in metrics_of(rec, b.against)]
            undefined = undefined_of(rec, b.against).get(b.metric)
            why = (f"undefined: {undefined}" if undefined else
                   "it records " + ", ".join(held) if held else "it records no metric there")
            outcomes.append(Outcome(b, False, None, (
                f"{b.label}: the comparison records no {b.metric} against the {b.against} "
                f"({why}); the bound cannot be judged")))
            continue
        r = metrics.MetricResult.from_dict(m)
        limit = b.max if b.max is not None else b.min
        if r.noise_floor and b.metric not in ("psnr", "ssim"):
            floor_e = metrics.error_form(b.metric, r.noise_floor)
            if NOISE_MARGIN * abs(floor_e) >= abs(metrics.error_form(b.metric, limit)):
                outcomes.append(Outcome(b, False, r.value, (
                    f"{b.label}: reference too noisy to judge (noise floor {r.noise_floor:.4g} "
                    f"x {NOISE_MARGIN:g} reaches the bound); render it with more spp")))
                continue
        ok = metrics.within_threshold(b.metric, r.value, limit)
        black = black_value(rec, b.against, b.metric) if black_must_fail else None
        if ok and black is not None and not null_fails(b, black):
            # A bound an all-black output passes gates nothing (a user's bounds file, or a
            # reference re-rendered since --propose kept its room from black)
            outcomes.append(Outcome(b, False, r.value, (
                f"{b.label}: an all-black output passes it too (black {black:.4g}, the method "
                f"{r.value:.4g}); a bound must fail black")))
            continue
        outcomes.append(Outcome(b, ok, r.value,
                                f"{b.label}: {'ok' if ok else 'FAILED'} (value {r.value:.4g})"))
    return outcomes


# How far apart two values of a metric must be for a bound to sit between them. The renderer
# reproduces bit for bit across processes on one driver (tests/robustness/test_determinism.py);
# other drivers are not measured here, and below MIN_MARGIN a bound would be a snapshot of
# today's output rather than a tolerance. A reference rendered with other spp moves a metric
# by up to its noise floor, hence FLOOR_MARGIN floors. A method that must give exactly zero
# (SSDO on the convex furnace sphere) may still differ by float rounding: ABS_MARGIN.
MIN_MARGIN = 0.05
FLOOR_MARGIN = 3.0
ABS_MARGIN = 1e-6


def least_room(value: float, floor: float) -> float:
    """The least distance above a measured ``value`` (error form) a bound must keep."""
    return max(abs(value) * MIN_MARGIN, FLOOR_MARGIN * abs(floor), ABS_MARGIN)


def separable(value: float, other: float, floor: float) -> bool:
    """Whether a bound can sit between the method's ``value`` and a broken output's ``other``
    (error forms) with :func:`least_room` on both sides: halfway, the bound ``--propose``
    writes, must keep that room from each."""
    return abs(other - value) > 2.0 * least_room(value, floor)


def black_value(rec: dict, against: str, metric: str) -> float | None:
    """The all-black output's ``metric`` in comparison ``rec``; None where it was not measured
    (HDR-FLIP and SSIM never are, :mod:`reports.nulls`), or where black is right: the output is
    all black and so, to within ABS_MARGIN, is the truth (SSDO on the convex furnace sphere).
    An all-black output the truth is not is the method's own value: a bound above it would pass
    black (a user's method that writes 0 had been given bounds that it and black passed)."""
    nulls = rec.get("nulls")
    black = (nulls.get("black") if isinstance(nulls, dict) else None) or {}
    if black.get("equals_output"):
        own = next((m for m in metrics_of(rec, against) if m["name"] == metric), None)
        if own is None or own["value"] is None:
            return None
        return None if metrics.error_form(metric, own["value"]) <= ABS_MARGIN else own["value"]
    return (black.get(against) or {}).get(metric)


def black_error(rec: dict, against: str, metric: str) -> float | None:
    """:func:`black_value` in the metric's error form."""
    v = black_value(rec, against, metric)
    return None if v is None else metrics.error_form(metric, v)


def distinguishable(rec: dict, name: str, null: dict, *, black_too: bool = True) -> bool:
    """Whether some measured metric that sees broken output ``name`` (:func:`nulls.required`:
    mean_bias is blind to a shift) puts it farther from the truth than the method, and
    :func:`separable` from it. With ``black_too``, that metric must also put an all-black
    output separably farther: a bound an all-black output passes is not written
    (:mod:`reports.propose`), so only such a metric can carry a bound that fails the null. If
    none does, no bound can fail the null and pass the method at this reference's noise and the
    gate's margins, and the gate is blind to it (said so, not failed)."""
    from . import nulls

    for against in AGAINST:
        for m in metrics_of(rec, against):
            v = (null.get(against) or {}).get(m["name"])
            if v is None or name not in (nulls.required(m["name"]) or ()):
                continue
            r = metrics.MetricResult.from_dict(m)
            mine, theirs = metrics.error_form(r.name, r.value), metrics.error_form(r.name, v)
            black = black_error(rec, against, r.name) if black_too else None
            nearest = theirs if black is None else min(theirs, black)
            # Bounds are upper bounds: only a null separably *worse* than the method can fail one.
            if nearest > mine and separable(mine, nearest, r.noise_floor or 0.0):
                return True
    return False


def _null_value(null: dict, b: Bound) -> float | None:
    return (null.get(b.against) or {}).get(b.metric)


def _separates(rec: dict, b: Bound, value: float) -> bool:
    """Whether ``b``'s metric puts a broken output's ``value`` separably worse than the method
    (:func:`separable`): only then does the bound failing it count as catching it. A bound
    that fails an output its metric cannot separate does so by the rounding of its last digit
    (halfway to black's mean_bias of 1 is exactly a half output's |mean_bias| when the method's
    is negative), and a change within the margins would let the output through."""
    m = next((m for m in metrics_of(rec, b.against) if m["name"] == b.metric), None)
    if m is None:
        return False
    r = metrics.MetricResult.from_dict(m)
    mine, theirs = metrics.error_form(r.name, r.value), metrics.error_form(r.name, value)
    return theirs > mine and separable(mine, theirs, r.noise_floor or 0.0)


def _has_off(method: str) -> bool:
    """Whether a built-in ``method`` has an effect-off output (AO's 1): a user method's is not
    known where its spec is not (``ssgi check`` reads a report, not the spec)."""
    from renderer import registry

    ms = registry.builtin().get(method)
    return ms is not None and ms.off_value != 0.0


def null_fails(b: Bound, value: float) -> bool:
    limit = b.max if b.max is not None else b.min
    return not metrics.within_threshold(b.metric, value, limit)


def judge_nulls(bounds: list[Bound], report: dict) -> list[Outcome]:
    """One outcome per comparison x broken output: passed when the comparison's bounds fail
    that output (at least one bound on a metric that sees it and separates it from the method,
    :func:`_separates`, rejects it), or when no metric the report measured puts it separably
    worse than the method (``blind``, :func:`distinguishable`: counted and named, never
    hidden). Failed too: an output the report lacks (``nulls.ALWAYS``, and a built-in AO
    method's ``off``) or a value of one that a bound needs; not measured is not blind. A
    comparison without bounds is not judged here; ``ssgi check`` fails it as ungated."""
    from . import nulls

    by_pair: dict[tuple, list[Bound]] = {}
    for b in bounds:
        by_pair.setdefault((b.scene, b.method), []).append(b)
    outcomes = []
    for rec in report["comparisons"]:
        # a bound on a metric the comparison does not record judges no output: judge() fails
        # it, and here it would have read as "a black output passes every bound"
        own = [b for b in by_pair.get((rec["scene"], rec["method"]), ()) if matches(b, rec)
               and any(x["name"] == b.metric for x in metrics_of(rec, b.against))]
        if rec.get("error") or rec.get("not_judged") or not own:
            continue
        where = f"{rec['scene']} {rec['method']}"
        if not isinstance(rec.get("nulls"), dict):
            outcomes.append(Outcome(None, False, None, f"{where}: the report has no null outputs "
                                    "to judge the gate with (re-run ssgi report)",
                                    pair=(rec["scene"], rec["method"])))
            continue
        # not measured is not blind: the gate's own check would pass unseen
        for name in nulls.ALWAYS + (("off",) if _has_off(rec["method"]) else ()):
            if not isinstance(rec["nulls"].get(name), dict):
                outcomes.append(Outcome(None, False, None, f"{where}: the report has no {name} "
                                        "output to judge the gate with (re-run ssgi report)",
                                        pair=(rec["scene"], rec["method"])))
        for name, null in sorted(rec["nulls"].items()):
            if not isinstance(null, dict) or null.get("equals_output"):
                continue
            unmeasured = [b for b in own if name in (nulls.required(b.metric) or ())
                          and _null_value(null, b) is None]
            if unmeasured:
                b = unmeasured[0]
                outcomes.append(Outcome(None, False, None, f"{where}: the report has no {b.metric} "
                                        f"of the {name} output (against {b.against}) to judge "
                                        "the gate with (re-run ssgi report)",
                                        pair=(rec["scene"], rec["method"])))
                continue
            # Only a metric that sees this output catches it, as distinguishable() counts: a
            # shift moves mean_bias only by the edge rows nulls.shifted repeats.
            caught = [(b, v) for b in own if (v := _null_value(null, b)) is not None
                      and name in (nulls.required(b.metric) or ()) and null_fails(b, v)
                      and _separates(rec, b, v)]
            if caught:
                b, v = caught[0]
                outcomes.append(Outcome(b, True, v, f"{where}: a {name} output fails the gate "
                                        f"({b.label}: {v:.4g})"))
            elif not distinguishable(rec, name, null):
                why = (f"a {name} output is separably worse than the method only by metrics "
                       "that put an all-black output no farther from the truth (a bound there "
                       "would pass black)" if distinguishable(rec, name, null, black_too=False)
                       else f"a {name} output is not separably worse than the method by any "
                       "metric (noise floors and margins)")
                outcomes.append(Outcome(None, True, None, f"{where}: {why}: no bound can fail "
                                        "it", blind=True, pair=(rec["scene"], rec["method"])))
            else:
                outcomes.append(Outcome(None, False, None, f"{where}: a {name} output passes "
                                        f"every bound; the gate cannot tell it from the method",
                                        pair=(rec["scene"], rec["method"])))
    return outcomes
