"""``ssgi bench --compare OLD.json``: which timings changed beyond the run-to-run noise.

Every timing of a bench result carries its repeats (:func:`reports.bench.spread`): the median
and the samples. The rule, on the log of the ratio of the medians:

    a timing changed when |ln(new median / old median)| > Z * u and the medians differ by
    MIN_CHANGE or more, where u = 1.2533 * sqrt(s_old**2 / n_old + s_new**2 / n_new)

``s`` is a run's relative noise of that timing: the samples' median absolute deviation over
the median, scaled to a standard deviation (:func:`mad_factor`), and never below the median of
that run's own figures over all its timings (three repeats give a noisy estimate; the pool
of some 100 timings does not). ``u`` is the standard error of the log ratio of two medians
(1.2533 sigma / sqrt(n) for each). So more repeats make the test sharper, and one outlier
repeat moves neither the median nor its noise.

Z and MIN_CHANGE were chosen by simulating pairs of runs of 105 timings with log-normal noise
of 2, 5 and 15 % at 2, 3, 5 and 20 repeats. ``python -m reports.bench_noise`` (2,000 pairs a
case, through :func:`compare` itself) gives: ``false``, the pairs of identical runs in which
some timing is flagged; ``20 %``, those in which one timing made 1.2x slower is caught;
``outlier``, the same for one made 1.5x slower while the old run has a 3x outlier repeat::

     noise  repeats   false   20 %  outlier
        2%        2   0.001   0.82     0.00
        2%        3   0.016   0.89     0.95
        2%        5   0.012   1.00     1.00
        2%       20   0.000   1.00     1.00
        5%        2   0.001   0.09     0.00
        5%        3   0.021   0.22     0.48
        5%        5   0.013   0.54     0.96
        5%       20   0.011   1.00     1.00
       15%        2   0.000   0.00     0.00
       15%        3   0.013   0.00     0.02
       15%        5   0.017   0.01     0.11
       15%       20   0.011   0.20     0.99

The rule before this one (|delta| > old spread + new spread, the spread being the largest
distance of a repeat from its median), simulated the same way before it was replaced,
flagged some timing in 98-100 % of the pairs of
identical runs at 2 and 3 repeats, grew less sensitive with more repeats (a 20 % change at
5 % noise: 82 % caught at 3 repeats, 19 % at 20) and never caught the outlier case.

A timing with fewer than 2 repeats, no samples or a median of 0 has no noise to weigh and is
never flagged. Measured are the per-pass wall times and each method's total per size, the
paired SSDO/SSAO pass ratio (higher is "slower") and HDR-FLIP's seconds per image; counts
(fetches per ray) and single-shot figures (Mitsuba throughput) are not timings with repeats
and are left out. Timings in only one of the runs, or in units that do not convert (ms and s
do), are counted and named, never dropped without a word.

Machines: the two results' ``machine`` records are compared field by field and every
difference is stated. When the CPU, the core count or the GL renderer differ the timings
measure the machines as much as the code: they are compared and flagged all the same, but a
slower timing does not fail the comparison.
"""
from __future__ import annotations

import functools
import json
import math
import statistics
from dataclasses import dataclass
from pathlib import Path

from scenes.errors import TOO_DEEP, TOO_MANY_DIGITS, InputError

from .schema import finite

#: Machine fields that make two results "another machine" (no failure on a slower timing).
MACHINE_IDENTITY = ("cpu", "cores", "gl_renderer")
#: Standard errors of the log ratio beyond which a timing changed: 3.5 kept the simulated
#: family-wise false alarms over 105 timings at 2.1 % or less (module docstring).
Z = 3.5
#: The smallest change of a median that counts: the same code on the same quiet machine moves
#: its medians by a few percent between sessions (load, clocks, caches) that no run's own
#: repeats see.
MIN_CHANGE = 0.05
#: A timing's units, in seconds: one converts to the other's before they are compared.
UNIT_SECONDS = {"s": 1.0, "ms": 1e-3}
#: The key (after its size) of the paired SSDO/SSAO ratio among the timings.
RATIO_KEY = "ssdo/ssao ratio"
RULE = (f"a timing changed when |ln(new median / old median)| > {Z} u and the medians differ by "
        f"{MIN_CHANGE:.0%} or more (u: the standard error of that log ratio, from each run's "
        "median absolute deviation, floored by the run's median noise over its timings)")


@functools.lru_cache(maxsize=None)
def mad_factor(n: int) -> float:
    """sigma / MAD for n normal samples, median-unbiased: the median of the scaled MAD is sigma
    (1.4826 for large n; 2.74 at 3 repeats, where the MAD is the smaller of two gaps). Computed
    once per n from 40,000 seeded draws (about 1 % precise)."""
    import numpy as np

    x = np.random.default_rng(0).standard_normal((40_000, n))
    mad = np.median(np.abs(x - np.median(x, axis=1, keepdims=True)), axis=1)
    return float(1.0 / np.median(mad))


def relative_noise(stats: dict) -> float | None:
    """A timing's own relative standard deviation (None: fewer than 2 samples or median 0)."""
    xs = stats.get("samples")
    if not isinstance(xs, list) or len(xs) < 2 or stats["median"] <= 0:
        return None
    m = statistics.median(xs)
    mad = statistics.median(abs(x - m) for x in xs)
    return mad_factor(len(xs)) * mad / stats["median"]


def pooled_noise(timings_: dict[str, dict]) -> float:
    """The median of a run's relative noise over its timings (0 when none has any)."""
    values = [r for r in map(relative_noise, timings_.values()) if r is not None]
    return statistics.median(values) if values else 0.0


@dataclass(frozen=True)
class Change:
    """One timing in both runs (``new`` in ``old``'s unit); ``*_pool``: each run's
    :func:`pooled_noise`."""

    key: str
    unit: str
    old: dict
    new: dict
    old_pool: float = 0.0
    new_pool: float = 0.0

    @property
    def delta(self) -> float:
        return self.new["median"] - self.old["median"]

    @staticmethod
    def noise(stats: dict, pool: float) -> float | None:
        """The relative noise the rule takes for one run's timing: its own, floored by the
        run's pool."""
        own = relative_noise(stats)
        return None if own is None else max(own, pool)

    @property
    def old_noise(self) -> float | None:
        return self.noise(self.old, self.old_pool)

    @property
    def new_noise(self) -> float | None:
        return self.noise(self.new, self.new_pool)

    @property
    def uncertainty(self) -> float | None:
        """The standard error of ln(new median / old median); None when not measurable."""
        so, sn = self.old_noise, self.new_noise
        if so is None or sn is None or self.new["median"] <= 0:
            return None
        return 1.2533 * math.sqrt(so * so / len(self.old["samples"])
                                  + sn * sn / len(self.new["samples"]))

    @property
    def measurable(self) -> bool:
        return self.uncertainty is not None

    @property
    def verdict(self) -> str:
        """``"slower"``, ``"faster"``, ``"within noise"`` or ``"no spread"``."""
        u = self.uncertainty
        if u is None:
            return "no spread"
        ratio = self.new["median"] / self.old["median"]
        if abs(math.log(ratio)) <= Z * u or abs(ratio - 1.0) < MIN_CHANGE:
            return "within noise"
        return "slower" if ratio > 1 else "faster"

    @property
    def ratio(self) -> float | None:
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


def _checked(stats: dict, where: str) -> dict:
    """A timing whose numbers a comparison can weigh: a finite median >= 0, a finite spread >= 0,
    whole repeats >= 1, and samples (where given) as many finite numbers >= 0 as the repeats
    (a NaN median compared as "faster"; a median given as a string was skipped)."""
    ok = (all(_number(stats[k]) and stats[k] >= 0 for k in ("median", "spread"))
          and _number(stats["repeats"]) and float(stats["repeats"]).is_integer()
          and stats["repeats"] >= 1 and isinstance(stats["unit"], str))
    if not ok:
        raise InputError(f"{where}: median and spread must be finite and >= 0, repeats a whole "
                         f"number >= 1, the unit a string; got median {stats['median']!r}, "
                         f"spread {stats['spread']!r}, repeats {stats['repeats']!r}, "
                         f"unit {stats['unit']!r}")
    xs = stats.get("samples")
    if xs is not None and not (isinstance(xs, list) and len(xs) == stats["repeats"]
                               and all(_number(x) and x >= 0 for x in xs)):
        raise InputError(f"{where}.samples must be {stats['repeats']!r} finite numbers >= 0 "
                         f"(one per repeat); got {json.dumps(xs)[:60]}")
    return stats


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
    try:
        data = json.loads(p.read_text())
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
    try:
        found = timings(data)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None
    if not found:
        raise InputError(f"{path}: no timing carries its repeats' spread (a bench "
                         "from before spreads were recorded?); rerun ssgi bench on the old commit")
    if not any(relative_noise(t) is not None for t in found.values()):
        raise InputError(f"{path}: no timing has 2 or more repeats with their samples, so "
                         "none can be weighed against its noise; rerun ssgi bench with "
                         "--repeats 5 or more")
    return data


def machine_differences(old: dict, new: dict) -> list[tuple[str, object, object]]:
    om, nm = old.get("machine", {}), new.get("machine", {})
    return [(k, om.get(k), nm.get(k)) for k in sorted(set(om) | set(nm)) if om.get(k) != nm.get(k)]


def same_machine(old: dict, new: dict) -> bool:
    return not any(k in MACHINE_IDENTITY for k, _, _ in machine_differences(old, new))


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


def _convertible(a: str, b: str) -> bool:
    return a == b or (a in UNIT_SECONDS and b in UNIT_SECONDS)


@dataclass(frozen=True)
class Unmatched:
    """The timings of one run only, and those whose units do not convert."""

    only_old: list[str]
    only_new: list[str]
    other_units: list[str]

    def rows(self) -> list[tuple[str, str]]:
        return ([(k, "only in OLD") for k in self.only_old]
                + [(k, "only in NEW") for k in self.only_new]
                + [(k, "units do not convert") for k in self.other_units])

    def summary(self) -> str:
        parts = [f"{len(v)} {what}" for what, v in (("only in OLD", self.only_old),
                                                    ("only in NEW", self.only_new),
                                                    ("in units that do not convert",
                                                     self.other_units)) if v]
        return ("; not compared: " + ", ".join(parts)) if parts else ""


def unmatched(old: dict, new: dict) -> Unmatched:
    before, after = timings(old), timings(new)
    return Unmatched([k for k in before if k not in after], [k for k in after if k not in before],
                     [k for k in after if k in before
                      and not _convertible(before[k]["unit"], after[k]["unit"])])


def compare(old: dict, new: dict) -> list[Change]:
    """Every timing present in both results (in units that convert), in the new result's order,
    the new one in the old one's unit."""
    before, after = timings(old), timings(new)
    common = [k for k in after if k in before
              and _convertible(before[k]["unit"], after[k]["unit"])]
    if not common:
        raise InputError(
            f"--compare: no timing in common (old sizes {old.get('sizes')}, quick={old.get('quick')}; "
            f"new sizes {new.get('sizes')}, quick={new.get('quick')}); compare runs of the same kind")
    pools = pooled_noise(before), pooled_noise(after)
    out = []
    for k in common:
        unit = before[k]["unit"]
        stats = after[k] if after[k]["unit"] == unit else _in_unit(after[k], unit)
        out.append(Change(k, unit, before[k], stats, *pools))
    return out


def _fmt(stats: dict, noise: float | None) -> str:
    tail = "" if noise is None else f" ± {noise:.0%}"
    return f"{stats['median']:.4g}{tail} (n={stats['repeats']})"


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
    lines.append(f"{'timing':<{width}}  {'old median ± noise':<26}  {'new median ± noise':<26}"
                 f"  {'change':>8}  {'u':>5}  verdict")
    for c in changes:
        if all_rows or c.verdict in ("slower", "faster"):
            ratio = "-" if c.ratio is None else f"x{c.ratio:.2f}"
            u = "-" if c.uncertainty is None else f"{c.uncertainty:.0%}"
            old_text, new_text = _fmt(c.old, c.old_noise), _fmt(c.new, c.new_noise)
            lines.append(f"{c.key:<{width}}  {old_text + ' ' + c.unit:<26}  "
                         f"{new_text + ' ' + c.unit:<26}  {ratio:>8}  {u:>5}  {c.verdict}")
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
