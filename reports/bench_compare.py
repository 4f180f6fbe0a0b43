"""``ssgi bench --compare OLD.json``: which timings changed beyond the run-to-run spread.

Every timing of a bench result carries its repeats (:func:`reports.bench.spread`): the median
and the spread, the largest distance of a repeat from that median. The rule:

    a timing changed when |new median - old median| > old spread + new spread

(the two bands around the medians that hold every repeat do not touch), slower or faster by
the sign. A timing with fewer than 2 repeats in either run has no spread and is never flagged.
Measured are the per-pass wall times and each method's total per size, the paired SSDO/SSAO
pass ratio (higher is "slower") and HDR-FLIP's seconds per image; counts (fetches per ray) and single-shot figures (Mitsuba throughput) are not
timings with repeats and are left out.

Machines: the two results' ``machine`` records are compared field by field and every
difference is stated. When the CPU, the core count or the GL renderer differ the timings
measure the machines as much as the code: they are compared and flagged all the same, but a
slower timing does not fail the comparison.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from scenes.errors import TOO_DEEP, TOO_MANY_DIGITS, InputError

from .schema import finite

#: Machine fields that make two results "another machine" (no failure on a slower timing).
MACHINE_IDENTITY = ("cpu", "cores", "gl_renderer")


#: The key (after its size) of the paired SSDO/SSAO ratio among the timings.
RATIO_KEY = "ssdo/ssao ratio"


@dataclass(frozen=True)
class Change:
    """One timing in both runs."""

    key: str
    unit: str
    old: dict
    new: dict

    @property
    def delta(self) -> float:
        return self.new["median"] - self.old["median"]

    @property
    def allowed(self) -> float:
        return self.old["spread"] + self.new["spread"]

    @property
    def measurable(self) -> bool:
        return self.old["repeats"] >= 2 and self.new["repeats"] >= 2

    @property
    def verdict(self) -> str:
        """``"slower"``, ``"faster"``, ``"within spread"`` or ``"no spread"``."""
        if not self.measurable:
            return "no spread"
        if abs(self.delta) <= self.allowed:
            return "within spread"
        return "slower" if self.delta > 0 else "faster"

    @property
    def ratio(self) -> float | None:
        return self.new["median"] / self.old["median"] if self.old["median"] > 0 else None


def _is_spread(obj) -> bool:
    return (isinstance(obj, dict) and all(k in obj for k in ("median", "spread", "repeats", "unit"))
            and all(isinstance(obj[k], (int, float)) and not isinstance(obj[k], bool)
                    for k in ("median", "spread", "repeats")))


def _objects(parent, key: str, where: str) -> dict:
    """``parent[key]``, an object of objects (missing: empty); else bad input naming it."""
    value = parent.get(key) if isinstance(parent, dict) else None
    if value is None:
        return {}
    if not isinstance(value, dict) or not all(isinstance(v, dict) for v in value.values()):
        raise InputError(f"{where}{key} must be an object of objects; got {json.dumps(value)[:60]}")
    return value


def _checked(stats: dict, where: str) -> dict:
    """A timing whose numbers a comparison can weigh: a finite median >= 0, a finite spread >= 0,
    whole repeats >= 1 (a NaN median compared as "faster", a negative spread as no band)."""
    ok = (all(finite(stats[k]) and stats[k] >= 0 for k in ("median", "spread"))
          and finite(stats["repeats"]) and float(stats["repeats"]).is_integer()
          and stats["repeats"] >= 1 and isinstance(stats["unit"], str))
    if not ok:
        raise InputError(f"{where}: median and spread must be finite and >= 0, repeats a whole "
                         f"number >= 1, the unit a string; got median {stats['median']!r}, "
                         f"spread {stats['spread']!r}, repeats {stats['repeats']!r}, "
                         f"unit {stats['unit']!r}")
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
    return data


def machine_differences(old: dict, new: dict) -> list[tuple[str, object, object]]:
    om, nm = old.get("machine", {}), new.get("machine", {})
    return [(k, om.get(k), nm.get(k)) for k in sorted(set(om) | set(nm)) if om.get(k) != nm.get(k)]


def same_machine(old: dict, new: dict) -> bool:
    return not any(k in MACHINE_IDENTITY for k, _, _ in machine_differences(old, new))


def compare(old: dict, new: dict) -> list[Change]:
    """Every timing present in both results, in the new result's order."""
    before, after = timings(old), timings(new)
    common = [k for k in after if k in before and before[k]["unit"] == after[k]["unit"]]
    if not common:
        raise InputError(
            f"--compare: no timing in common (old sizes {old.get('sizes')}, quick={old.get('quick')}; "
            f"new sizes {new.get('sizes')}, quick={new.get('quick')}); compare runs of the same kind")
    return [Change(k, after[k]["unit"], before[k], after[k]) for k in common]


def _fmt(stats: dict) -> str:
    return f"{stats['median']:.4g} ± {stats['spread']:.2g} (n={stats['repeats']})"


def table(old: dict, new: dict, changes: list[Change], *, all_rows: bool = False) -> str:
    """The comparison as text: the rule, the machines, the flagged timings (every timing with
    `all_rows`) and a count per verdict."""
    lines = ["a timing changed when |new median - old median| > old spread + new spread "
             "(spread: the largest distance of a repeat from its run's median)"]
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
    width = max(len(c.key) for c in changes)
    lines.append(f"{'timing':<{width}}  {'old median ± spread':<24}  {'new median ± spread':<24}"
                 f"  {'change':>8}  verdict")
    for c in changes:
        if all_rows or c.verdict in ("slower", "faster"):
            ratio = "-" if c.ratio is None else f"x{c.ratio:.2f}"
            lines.append(f"{c.key:<{width}}  {_fmt(c.old) + ' ' + c.unit:<24}  "
                         f"{_fmt(c.new) + ' ' + c.unit:<24}  {ratio:>8}  {c.verdict}")
    counts = {v: sum(c.verdict == v for c in changes)
              for v in ("slower", "faster", "within spread", "no spread")}
    lines.append(f"{len(changes)} timings: " + ", ".join(f"{n} {v}" for v, n in counts.items()))
    return "\n".join(lines)


def slower(changes: list[Change]) -> list[Change]:
    """The timings slower beyond the spread that count against a run. The SSDO/SSAO ratio is
    shown but never counts: it rises when SSAO gets faster, and an SSDO that got slower
    counts on its own pass."""
    return [c for c in changes if c.verdict == "slower" and not c.key.endswith(RATIO_KEY)]


def regressed(old: dict, new: dict, changes: list[Change]) -> bool:
    """Whether the comparison fails: a timing slower beyond the spread (:func:`slower`), on the
    same machine."""
    return same_machine(old, new) and bool(slower(changes))
