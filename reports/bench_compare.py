"""``ssgi bench --compare OLD.json``: which timings changed beyond the run-to-run noise.

Every timing of a bench result carries its repeats (:func:`reports.bench.spread`): the median
and the samples. The rule is a two-sample t-test on the logs of the samples, one per timing,
with the family of timings compared held to ALPHA (Bonferroni):

    a timing changed when |d| > t(1 - ALPHA / 2K, n_old + n_new - 2) * u and
    |exp(d) - 1| >= MIN_CHANGE

``d`` is the difference of the mean log samples (exp(d): the ratio of the geometric means),
``u`` its standard error from the two runs' pooled variance of the logs, ``K`` the number of
timings weighed. Each timing's noise is its own, whatever the others' (timings differ: a
composite of 0.1 ms is relatively far noisier than a pass of 30 ms), and the t quantile pays
for estimating it from few repeats: under log-normal noise of any mix the chance that some
timing of two identical runs is flagged is about ALPHA (0.2-5.9 % below, where 1,000 pairs
are good to about 1.4 %). An outlier repeat widens its
timing's noise: a change can be missed, none is invented. More repeats shrink ``u`` and the
quantile together.

``python -m reports.bench_noise`` measures it on made-up runs of 105 timings whose truth is
known (1,000 pairs a case, through :func:`compare` itself): ``false``, the pairs of identical
runs in which some timing is flagged; ``20 %``, those in which one timing made 1.2x slower is
caught; ``outlier``, the same for one made 1.5x slower while the old run has a 3x outlier
repeat; ``mixed``: each timing's noise drawn log-uniform in 1-20 %::

     noise  repeats   false   20 %  outlier
        2%        2   0.007   0.05     0.00
        2%        3   0.007   0.65     0.00
        2%        5   0.002   1.00     0.00
        2%       20   0.000   1.00     1.00
        5%        2   0.027   0.01     0.00
        5%        3   0.034   0.07     0.00
        5%        5   0.046   0.57     0.00
        5%       20   0.038   1.00     1.00
       15%        2   0.052   0.00     0.00
       15%        3   0.049   0.00     0.00
       15%        5   0.047   0.01     0.00
       15%       20   0.059   0.53     0.92
     mixed        2   0.025   0.02     0.00
     mixed        3   0.036   0.31     0.00
     mixed        5   0.033   0.57     0.00
     mixed       20   0.021   0.91     0.98

Two rules before this one flagged far more: the bands median +- largest distance of a repeat
do not touch (some timing flagged in 98-100 % of pairs of identical runs at 2 and 3 repeats),
and a MAD-based standard error floored by the run's median noise (under 2.1 % with equal noise
in every timing, but 56 % at 3 repeats with the mixed noise, since a noisy timing's noise was
floored to its quieter neighbours').

A timing with fewer than 2 repeats in either run, a sample of 0 or no spread at all has no
noise to weigh and is never flagged. Measured are the per-pass wall times and each method's
total per size, the paired SSDO/SSAO pass ratio (higher is "slower") and HDR-FLIP's seconds
per image; counts (fetches per ray) and single-shot figures (Mitsuba throughput) are not
timings with repeats and are left out. Timings in only one of the runs, or in units that do
not convert (ms and s do), are counted and named, never dropped without a word.

Machines: the two results' ``machine`` records are compared field by field and every
difference is stated. When the CPU, its vector instructions (``simd``, where both results
record them), the core count or the GL renderer differ the timings measure the machines as
much as the code: they are compared and flagged all the same, but a slower timing does not
fail the comparison.
"""
from __future__ import annotations

import functools
import json
import math
import statistics
from dataclasses import dataclass
from pathlib import Path

from scenes.errors import TOO_DEEP, TOO_MANY_DIGITS, InputError

from .bench_rule import ALPHA, MIN_CHANGE
from .schema import NotJson, finite, finite_json

#: Machine fields that make two results "another machine" (no failure on a slower timing).
MACHINE_IDENTITY = ("cpu", "cores", "gl_renderer", "simd")
#: Of those, the ones a result from before they were recorded lacks: they make another machine
#: only when both results hold them (a difference is still stated).
RECORDED_SINCE = ("simd",)
#: A timing's units, in seconds: one converts to the other's before they are compared.
UNIT_SECONDS = {"s": 1.0, "ms": 1e-3}
#: More repeats than a bench takes are refused (``--repeats`` goes to 100).
MAX_REPEATS = 1000
#: A timing's numbers, in its unit: 0 (a pass with nothing to do) or within these. A ms or an s
#: of a benchmark is nowhere near either; beyond them the ratio of two runs (1e-300 ms against
#: 1e300 ms) overflowed a float and the comparison was an internal error.
MIN_TIMING, MAX_TIMING = 1e-12, 1e12
#: Statistics a timing may carry besides median and spread (converted with its unit).
OPTIONAL_STATS = ("mad", "min", "max")
#: The key (after its size) of the paired SSDO/SSAO ratio among the timings.
RATIO_KEY = "ssdo/ssao ratio"
RULE = (f"a timing changed when a t-test on the logs of its repeats finds the two runs apart "
        f"(all timings together wrong at most {ALPHA:.0%} of the time) and by "
        f"{MIN_CHANGE:.0%} or more")


def _logs(stats: dict) -> list[float] | None:
    xs = stats.get("samples")
    if not isinstance(xs, list) or len(xs) < 2 or any(x <= 0 for x in xs):
        return None
    return [math.log(x) for x in xs]


@functools.lru_cache(maxsize=None)
def critical(k: int, df: int) -> float:
    """The two-sided t quantile that holds ``k`` tests together to :data:`ALPHA`."""
    from scipy.stats import t

    return float(t.ppf(1.0 - ALPHA / (2.0 * max(k, 1)), df))


@dataclass(frozen=True)
class Change:
    """One timing in both runs (``new`` in ``old``'s unit); ``k``: the timings weighed with it
    (the test's family)."""

    key: str
    unit: str
    old: dict
    new: dict
    k: int = 1

    @functools.cached_property
    def _test(self) -> tuple[float, float, int] | None:
        """(d, u, degrees of freedom), None when not measurable."""
        a, b = _logs(self.old), _logs(self.new)
        if a is None or b is None:
            return None
        df = len(a) + len(b) - 2
        ma, mb = statistics.fmean(a), statistics.fmean(b)
        ss = sum((x - ma) ** 2 for x in a) + sum((x - mb) ** 2 for x in b)
        u = math.sqrt(ss / df * (1.0 / len(a) + 1.0 / len(b)))
        if u == 0.0:  # every repeat the same: a noise of 0 cannot be weighed
            return None
        return mb - ma, u, df

    @property
    def uncertainty(self) -> float | None:
        """The standard error of the log ratio of the geometric means; None: not measurable."""
        t = self._test
        return None if t is None else t[1]

    @property
    def threshold(self) -> float | None:
        """How far the log ratio must be to count: the family's t quantile times ``u``."""
        t = self._test
        return None if t is None else critical(self.k, t[2]) * t[1]

    @property
    def verdict(self) -> str:
        """``"slower"``, ``"faster"``, ``"within noise"`` or ``"no spread"``."""
        t = self._test
        if t is None:
            return "no spread"
        d, u, df = t
        if abs(d) <= critical(self.k, df) * u or abs(math.exp(d) - 1.0) < MIN_CHANGE:
            return "within noise"
        return "slower" if d > 0 else "faster"

    @property
    def ratio(self) -> float | None:
        """The ratio of the geometric means where measurable, else of the medians."""
        t = self._test
        if t is not None:
            return math.exp(t[0])
        return self.new["median"] / self.old["median"] if self.old["median"] > 0 else None


def _is_spread(obj) -> bool:
    """A timing record (its numbers are checked by :func:`_checked`, never skipped when wrong)."""
    return isinstance(obj, dict) and all(k in obj for k in ("median", "spread", "repeats", "unit"))


def _objects(parent, key: str, where: str) -> dict:
    """``parent[key]``, an object of objects (missing: empty); else bad input naming it."""
    value = parent.get(key) if isinstance(parent, dict) else None
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(isinstance(v, dict) for v in value.values()):
        raise InputError(f"{where}{key} must be an object of objects; got {json.dumps(value)[:60]}")
    return value


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and finite(v)


def _timing_number(v) -> bool:
    return _number(v) and (v == 0 or MIN_TIMING <= v <= MAX_TIMING)


def _checked(stats: dict, where: str) -> dict:
    """A timing whose numbers a comparison can weigh: a median, a spread (and mad, min, max
    where given) and samples (where given, as many as the repeats), each 0 or within
    [MIN_TIMING, MAX_TIMING]; whole repeats >= 1 (a NaN median compared as "faster"; a median
    given as a string was skipped)."""
    ok = (all(_number(stats[k]) and stats[k] >= 0 for k in ("median", "spread"))
          and _number(stats["repeats"]) and float(stats["repeats"]).is_integer()
          and 1 <= stats["repeats"] <= MAX_REPEATS and isinstance(stats["unit"], str))
    if not ok:
        raise InputError(f"{where}: median and spread must be finite and >= 0, repeats a whole "
                         f"number in 1..{MAX_REPEATS}, the unit a string; got median "
                         f"{stats['median']!r}, "
                         f"spread {stats['spread']!r}, repeats {stats['repeats']!r}, "
                         f"unit {stats['unit']!r}")
    for k in ("median", "spread", *(k for k in OPTIONAL_STATS if k in stats)):
        if not _timing_number(stats[k]):
            raise InputError(f"{where}.{k} must be 0 or a number in [{MIN_TIMING:g}, "
                             f"{MAX_TIMING:g}] {stats['unit']}; got {json.dumps(stats[k])[:60]}")
    xs = stats.get("samples")
    if xs is not None and not (isinstance(xs, list) and len(xs) == stats["repeats"]
                               and all(_timing_number(x) for x in xs)):
        raise InputError(f"{where}.samples must be {stats['repeats']!r} numbers, each 0 or in "
                         f"[{MIN_TIMING:g}, {MAX_TIMING:g}] (one per repeat); got "
                         f"{json.dumps(xs)[:60]}")
    if xs is not None:
        # The table shows the medians and the verdict weighs the samples: a median that is not
        # theirs (an edited file) had printed 23.55 -> 47.1 ms beside "x1.00, within noise".
        own = statistics.median(xs)
        if not math.isclose(stats["median"], own, rel_tol=1e-9, abs_tol=1e-300):
            raise InputError(f"{where}: median {stats['median']!r} is not the median of its "
                             f"samples ({own!r}); the file was edited or damaged")
    return stats


def row_identities(result: dict) -> dict[str, str]:
    """What each pass-time timing measured, beyond its key: the scene and settings of its row
    (``ssgi bench`` writes both), as canonical JSON."""
    out = {}
    for size, methods in _objects(result, "pass_times", "").items():
        for method, row in _objects(result["pass_times"], size, "pass_times.").items():
            ident = json.dumps({"scene": row.get("scene"), "settings": row.get("settings")},
                               sort_keys=True)
            for name in _objects(row, "passes", f"pass_times.{size}.{method}.").keys():
                out[f"{size}px {method} pass {name}"] = ident
            out[f"{size}px {method} total"] = ident
    return out


def timings(result: dict) -> dict[str, dict]:
    """The timings with repeats of a bench result, by a readable key. A result whose layout
    or numbers are not a bench's is bad input (:class:`InputError`, naming the field)."""
    out = {}

    def add(key, stats, where):
        if _is_spread(stats):
            out[key] = _checked(stats, where)

    for size, methods in _objects(result, "pass_times", "").items():
        for method, row in _objects(result["pass_times"], size, "pass_times.").items():
            at = f"pass_times.{size}.{method}"
            for name, p in _objects(row, "passes", f"{at}.").items():
                add(f"{size}px {method} pass {name}", p.get("wall"), f"{at}.passes.{name}.wall")
            add(f"{size}px {method} total", row.get("total"), f"{at}.total")
    ratio = result.get("ssdo_over_ssao")
    if isinstance(ratio, dict):  # higher: SSDO's pass costs more beside SSAO's ("slower")
        add(f"{ratio.get('size')}px {RATIO_KEY}", ratio.get("ratios"), "ssdo_over_ssao.ratios")
    flip = result.get("flip")
    if flip is not None and not isinstance(flip, dict):
        raise InputError(f"flip must be an object; got {json.dumps(flip)[:60]}")
    for size, row in _objects(flip, "sizes", "flip.").items():
        add(f"{size}px flip_hdr image", row.get("seconds"), f"flip.sizes.{size}.seconds")
    return out


def load(path, option: str = "--compare") -> dict:
    """A bench result with timings that carry spreads; anything else is bad input (one line
    naming `option` and the file)."""
    p, path = Path(path), f"{option} {path}"
    if p.exists() and not p.is_file():  # /dev/zero read until memory ran out; a FIFO waits
        raise InputError(f"{path}: not a regular file (a directory, a device or a FIFO)")
    try:
        data = finite_json(p.read_text())
    except NotJson as exc:
        # NaN in a field nothing checks (the machine's) had reached --json's writer: exit 70
        raise InputError(f"{path}: {exc} (a bench result holds finite numbers only)") from None
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read it ({exc})") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise InputError(f"{path}: {TOO_DEEP}") from None
    except ValueError:  # an integer of more digits than Python converts
        raise InputError(f"{path}: {TOO_MANY_DIGITS}") from None
    if not isinstance(data, dict) or not isinstance(data.get("machine"), dict) \
            or not isinstance(data.get("pass_times"), dict):
        raise InputError(f"{path}: not an ssgi bench result (needs 'machine' and "
                         "'pass_times' objects)")
    sizes = data.get("sizes", [])
    if not isinstance(sizes, list) or not all(isinstance(x, int | str) and not isinstance(x, bool)
                                              for x in sizes):
        raise InputError(f"{path}: 'sizes' must be a list of film sizes (1024 or "
                         f"\"1920x1080\"); got {json.dumps(sizes)[:60]}")
    try:
        found = timings(data)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    if not found:
        raise InputError(f"{path}: no timing carries its repeats' spread (a bench "
                         "from before spreads were recorded?); rerun ssgi bench on the old commit")
    # The SSDO/SSAO ratio never fails a comparison, and it has 2 rounds even at --repeats 1:
    # a file in which it alone can be weighed is one in which nothing can be flagged.
    if not any(_logs(t) is not None for k, t in found.items() if not k.endswith(RATIO_KEY)):
        raise InputError(f"{path}: no timing has 2 or more repeats with their samples, so "
                         "none can be weighed against its noise; rerun ssgi bench with "
                         "--repeats 5 or more")
    if not isinstance(data.get("quick", False), bool):
        raise InputError(f"{path}: 'quick' must be true or false; got "
                         f"{json.dumps(data['quick'])[:60]}")
    return data


def machine_differences(old: dict, new: dict) -> list[tuple[str, object, object]]:
    om, nm = old.get("machine", {}), new.get("machine", {})
    return [(k, om.get(k), nm.get(k)) for k in sorted(set(om) | set(nm)) if om.get(k) != nm.get(k)]


def same_machine(old: dict, new: dict) -> bool:
    om, nm = old.get("machine", {}), new.get("machine", {})
    return not any(k in MACHINE_IDENTITY and (k not in RECORDED_SINCE or (k in om and k in nm))
                   for k, _, _ in machine_differences(old, new))


def _in_unit(stats: dict, unit: str) -> dict:
    """``stats`` converted to ``unit`` (both in :data:`UNIT_SECONDS`)."""
    f = UNIT_SECONDS[stats["unit"]] / UNIT_SECONDS[unit]
    out = {**stats, "unit": unit}
    for k in ("median", "spread", "mad", "min", "max"):
        if k in stats:
            out[k] = stats[k] * f
    if isinstance(stats.get("samples"), list):
        out["samples"] = [x * f for x in stats["samples"]]
    return out


def _times(log_ratio: float) -> str:
    """exp(log_ratio) as a factor; a noise so wide that no change within 1000x can be told
    is said so (its exp had overflowed a float with --all)."""
    return f"x{math.exp(log_ratio):.2f}" if log_ratio < math.log(1000.0) else ">x1000"


def _convertible(a: str, b: str) -> bool:
    return a == b or (a in UNIT_SECONDS and b in UNIT_SECONDS)


@dataclass(frozen=True)
class Unmatched:
    """The timings of one run only, those whose units do not convert, and those whose rows
    measured another scene or other settings."""

    only_old: list[str]
    only_new: list[str]
    other_units: list[str]
    other_rows: list[str]

    def rows(self) -> list[tuple[str, str]]:
        return ([(k, "only in OLD") for k in self.only_old]
                + [(k, "only in NEW") for k in self.only_new]
                + [(k, "units do not convert") for k in self.other_units]
                + [(k, "another scene or other settings") for k in self.other_rows])

    def summary(self) -> str:
        parts = [f"{len(v)} {what}" for what, v in (("only in OLD", self.only_old),
                                                    ("only in NEW", self.only_new),
                                                    ("in units that do not convert",
                                                     self.other_units),
                                                    ("of another scene or other settings",
                                                     self.other_rows)) if v]
        return ("; not compared: " + ", ".join(parts)) if parts else ""


def _same_row(old: dict, new: dict):
    """key -> whether both runs' rows measured the same scene with the same settings (a commit
    that changed the bench's scenes or settings had read as a regression of the same timing)."""
    a, b = row_identities(old), row_identities(new)
    return lambda key: a.get(key) == b.get(key)


def unmatched(old: dict, new: dict) -> Unmatched:
    before, after = timings(old), timings(new)
    same = _same_row(old, new)
    both = [k for k in after if k in before]
    return Unmatched([k for k in before if k not in after], [k for k in after if k not in before],
                     [k for k in both if not _convertible(before[k]["unit"], after[k]["unit"])],
                     [k for k in both if _convertible(before[k]["unit"], after[k]["unit"])
                      and not same(k)])


def compare(old: dict, new: dict) -> list[Change]:
    """Every timing present in both results (in units that convert, of rows that measured the
    same scene with the same settings), in the new result's order, the new one in the old
    one's unit."""
    before, after = timings(old), timings(new)
    same = _same_row(old, new)
    common = [k for k in after if k in before and same(k)
              and _convertible(before[k]["unit"], after[k]["unit"])]
    if not common:
        raise InputError(
            f"--compare: no timing in common (old sizes {old.get('sizes')}, quick={old.get('quick')}; "
            f"new sizes {new.get('sizes')}, quick={new.get('quick')}); compare runs of the same kind")
    pairs = []
    for k in common:
        unit = before[k]["unit"]
        # MAX_TIMING keeps a converted timing finite (1e306 s, inf in ms, had printed "xinf
        # xnan" and, with --json, ended in an internal error)
        converted = after[k] if after[k]["unit"] == unit else _in_unit(after[k], unit)
        pairs.append((k, unit, before[k], converted))
    weighed = sum(_logs(a) is not None and _logs(b) is not None for _, _, a, b in pairs)
    return [Change(k, unit, a, b, weighed) for k, unit, a, b in pairs]


def _fmt(stats: dict) -> str:
    return f"{stats['median']:.4g} (n={stats['repeats']})"


def table(old: dict, new: dict, changes: list[Change], *, all_rows: bool = False) -> str:
    """The comparison as text: the rule, the machines, the flagged timings (every timing with
    `all_rows`), a count per verdict and what was not compared."""
    lines = [RULE]
    diffs = machine_differences(old, new)
    if not diffs:
        lines.append(f"machine: the same ({new['machine'].get('cpu')}, "
                     f"{new['machine'].get('cores')} cores, {new['machine'].get('gl_renderer')})")
    else:
        kind = "the same machine" if same_machine(old, new) else "ANOTHER MACHINE"
        lines.append(f"machine: {kind}; differs in " + "; ".join(
            f"{k}: {a!r} -> {b!r}" for k, a, b in diffs))
        if kind != "the same machine":
            lines.append("  timings across machines measure the machines too: flagged, but a "
                         "slower one does not fail")
    missing = unmatched(old, new)
    width = max(len(k) for k in [c.key for c in changes] + [k for k, _ in missing.rows()])
    lines.append(f"{'timing':<{width}}  {'old median':<20}  {'new median':<20}"
                 f"  {'change':>8}  {'needs':>6}  verdict")
    lines.append("  change: the ratio of the repeats' geometric means, which the test weighs "
                 "(the medians' ratio where it cannot)")
    for c in changes:
        if all_rows or c.verdict in ("slower", "faster"):
            ratio = "-" if c.ratio is None else f"x{c.ratio:.2f}"
            needs = "-" if c.threshold is None else _times(c.threshold)
            lines.append(f"{c.key:<{width}}  {_fmt(c.old) + ' ' + c.unit:<20}  "
                         f"{_fmt(c.new) + ' ' + c.unit:<20}  {ratio:>8}  {needs:>6}  "
                         f"{c.verdict}")
    if all_rows:
        lines += [f"{k:<{width}}  {what}" for k, what in missing.rows()]
    counts = {v: sum(c.verdict == v for c in changes)
              for v in ("slower", "faster", "within noise", "no spread")}
    lines.append(f"{len(changes)} timings: " + ", ".join(f"{n} {v}" for v, n in counts.items())
                 + missing.summary())
    return "\n".join(lines)


def slower(changes: list[Change]) -> list[Change]:
    """The timings slower beyond the noise that count against a run. The SSDO/SSAO ratio is
    shown but never counts: it rises when SSAO gets faster, and an SSDO that got slower
    counts on its own pass."""
    return [c for c in changes if c.verdict == "slower" and not c.key.endswith(RATIO_KEY)]


def regressed(old: dict, new: dict, changes: list[Change]) -> bool:
    """Whether the comparison fails: a timing slower beyond the noise (:func:`slower`), on the
    same machine."""
    return same_machine(old, new) and bool(slower(changes))
