"""The report's JSON data model: versioned; HTML, Markdown and JUnit are views of it.

Volatile fields (timestamps, timings, the machine) live under ``generated`` and each record's
``timing``; :func:`stable_view` drops them, and what is left is byte-stable for the same inputs.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from scenes import atomic
from scenes.errors import TOO_DEEP, TOO_MANY_DIGITS, InputError

SCHEMA = "ssgi-validate/report"
SCHEMA_VERSION = 1
VOLATILE_RECORD_FIELDS = ("timing",)


class ReportError(InputError):
    """A report file that is missing, malformed or of another schema version."""


def new_report(comparisons: list[dict], *, scenes: dict, generated: dict) -> dict:
    return {"schema": SCHEMA, "schema_version": SCHEMA_VERSION, "generated": generated,
            "scenes": scenes, "comparisons": comparisons, "baseline": None,
            "regressions": []}


def dumps(report: dict) -> str:
    return json.dumps(report, indent=2, sort_keys=True, allow_nan=False) + "\n"


def write(path: Path, report: dict) -> Path:
    """Atomically: temporary name in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, dumps(report))


def write_text(path: Path, text: str) -> Path:
    """Atomically (:func:`scenes.atomic.write_text`), making the folder if it is missing: the
    output checks only try the folder (:func:`scenes.outputs.check_output_dir`), and leave none
    behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic.write_text(path, text)


def read_user_file(path: Path, what: str) -> str:
    """The text of a file the user named; a missing or unreadable one is one clear error, and
    so is one that is not a regular file (/dev/zero was read until memory ran out, a FIFO
    waited for a writer)."""
    if Path(path).exists() and not Path(path).is_file():
        raise ReportError(f"{what} {path} is not a regular file (a directory, a device or a "
                          "FIFO)")
    try:
        return Path(path).read_text()
    except FileNotFoundError:
        raise ReportError(f"{what} {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ReportError(f"{what} {path} cannot be read: {exc}") from None


def load(path: Path, what: str = "report") -> dict:
    """A report read back and validated; ``what`` names the file in its errors (a report given
    as ``--baseline`` is said to be the baseline)."""
    path = Path(path)
    text = read_user_file(path, what)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ReportError(f"{what} {path} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    except ValueError:  # an integer of more digits than Python converts (4300)
        raise ReportError(f"{what} {path}: {TOO_MANY_DIGITS}") from None
    except RecursionError:
        raise ReportError(f"{what} {path}: {TOO_DEEP}") from None
    where = path if what == "report" else f"{what} {path}"
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ReportError(f"{where} is not an ssgi report (schema must be {SCHEMA!r})")
    if data.get("schema_version") != SCHEMA_VERSION or isinstance(data.get("schema_version"), bool):
        raise ReportError(f"{where}: schema_version must be {SCHEMA_VERSION}; "
                          f"got {data.get('schema_version')!r}")
    validate(data, where)
    _one_line_messages(data)
    return data


def _one_line_messages(report: dict) -> None:
    """The messages a reader prints in one line, made :func:`printable_line` in place: a
    newline in one had made ssgi check's stderr line three, a lone surrogate an internal error
    (UnicodeEncodeError) writing it or its JUnit file. A report of an older writer, or of
    another tool, stays readable."""
    for c in report["comparisons"]:
        for key in ("error", "not_judged"):
            if isinstance(c.get(key), str):
                c[key] = printable_line(c[key])
    base = report.get("baseline")
    if isinstance(base, dict) and isinstance(base.get("path"), str):
        base["path"] = printable_line(base["path"])


def validate(report: dict, where) -> None:
    """Every field a consumer of a report reads (``ssgi check``, ``--propose``, JUnit, a
    baseline) has its type: a report of the right schema tag but the wrong structure is one
    :class:`ReportError` naming the field, never a crash later."""
    comparisons = report.get("comparisons")
    if not isinstance(comparisons, list):
        raise ReportError(f"{where}: 'comparisons' must be a list; got {_kind(comparisons)}")
    for key, kind in (("scenes", dict), ("generated", dict), ("regressions", list)):
        if key in report and not isinstance(report[key], kind):
            raise ReportError(f"{where}: {key!r} must be a {kind.__name__}; "
                              f"got {_kind(report[key])}")
    for i, r in enumerate(report.get("regressions") or []):  # ssgi check fails them by name
        at = f"{where}: regressions[{i}]"
        if not isinstance(r, dict):
            raise ReportError(f"{at} must be a table; got {_kind(r)}")
        for key in ("scene", "method", "metric"):
            _string(r.get(key), f"{at}.{key}", name=True)
        if r.get("against") is not None and r["against"] not in ("reference", "visible",
                                                                  "screen"):
            raise ReportError(f"{at}.against must be reference, visible or screen; got "
                              f"{_kind(r['against'])}")
    if report.get("baseline") is not None and not isinstance(report["baseline"], dict):
        raise ReportError(f"{where}: 'baseline' must be a table or null; got "
                          f"{_kind(report['baseline'])}")
    base = report.get("baseline")
    if isinstance(base, dict) and "path" in base and not isinstance(base["path"], str):
        # any string: `ssgi report --baseline ' '` writes the path as it was given
        raise ReportError(f"{where}: baseline.path must be a string; got {_kind(base['path'])}")
    seen = {}
    for i, c in enumerate(comparisons):
        at = f"{where}: comparisons[{i}]"
        _comparison(c, at)
        pair = (c["scene"], c["method"])
        if pair in seen:
            raise ReportError(f"{at}: a second comparison of {pair[0]} {pair[1]} (the first is "
                              f"comparisons[{seen[pair]}]); a report holds one per scene and "
                              "method")
        seen[pair] = i


class NotJson(ValueError):
    """A number Python's JSON reader takes and no JSON record holds: NaN, Infinity, 1e999."""


def _no_constant(name: str):
    raise NotJson(f"{name} is not JSON")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):  # 1e999
        raise NotJson(f"{text[:30]} is beyond a float's range")
    return value


def finite_json(text: str):
    """``json.loads`` of ``text`` holding finite numbers only (:class:`NotJson` otherwise): what
    a user's file gives must be what a ``--json`` record can hold again."""
    return json.loads(text, parse_constant=_no_constant, parse_float=_finite_float)


def _kind(value) -> str:
    return "null" if value is None else f"{type(value).__name__} {json.dumps(value)[:40]}"


def finite(value) -> bool:
    """A number (not a bool) a float holds finitely: an integer beyond any float (a JSON or
    TOML number of 400 digits) is not one, and math.isfinite raises on it."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _number(value, at: str, *, allow_inf=False, allow_none=False, low=None) -> None:
    if value is None and allow_none:
        return
    if allow_inf and value in ("inf", "-inf"):
        return
    ok = finite(value)
    if not ok or (low is not None and value < low):
        rule = "a finite number" + (f" >= {low:g}" if low is not None else "")
        rule += " (or 'inf')" if allow_inf else ""
        rule += " or null" if allow_none else ""
        raise ReportError(f"{at} must be {rule}; got {_kind(value)}")


def printable_line(text) -> str:
    """``text`` as one printable line, the form the names and messages of a report take: its
    whitespace runs made one space, any other control or format character escaped (a report
    the product wrote is one its own reader accepts)."""
    line = " ".join(str(text).split())
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                   for c in line)


def _string(value, at: str, *, optional=False, name=False) -> None:
    if value is None and optional:
        return
    if not isinstance(value, str) or not value.strip():
        raise ReportError(f"{at} must be a non-empty string; got {_kind(value)}")
    if name and not value.isprintable():
        # a name goes into one-line messages: a newline or a terminal escape would break them
        raise ReportError(f"{at} must be printable (no control or format characters); got "
                          f"{value!r}")


def _metric_list(value, at: str) -> None:
    import metrics

    if not isinstance(value, list):
        raise ReportError(f"{at} must be a list of metrics; got {_kind(value)}")
    names = set()
    for j, m in enumerate(value):
        here = f"{at}[{j}]"
        if not isinstance(m, dict):
            raise ReportError(f"{here} must be a metric (a table with name and value); "
                              f"got {_kind(m)}")
        if not isinstance(m.get("name"), str) or m["name"] not in metrics.METRICS:
            raise ReportError(f"{here}.name must be one of {', '.join(metrics.METRICS)}; "
                              f"got {_kind(m.get('name'))}")
        if m["name"] in names:
            raise ReportError(f"{here}: metric {m['name']!r} is listed twice")
        names.add(m["name"])
        psnr = m["name"] == "psnr"  # the one metric with an infinite value (equal images)
        _number(m.get("value"), f"{here}.value ({m['name']})", allow_inf=psnr)
        low, high = metrics.VALUE_RANGE[m["name"]]
        if isinstance(m["value"], (int, float)) and not low <= m["value"] <= high:
            raise ReportError(f"{here}.value ({m['name']}) must lie in [{low:g}, {high:g}]; "
                              f"got {m['value']!r}")
        _number(m.get("noise_floor"), f"{here}.noise_floor ({m['name']})", allow_inf=psnr,
                allow_none=True, low=0)
        for key, kind in (("params", dict), ("lower_is_better", bool), ("signed", bool)):
            if key in m and not isinstance(m[key], kind):
                raise ReportError(f"{here}.{key} must be a {kind.__name__}; got {_kind(m[key])}")
        if "mask_pixels" in m and (not isinstance(m["mask_pixels"], int)
                                   or isinstance(m["mask_pixels"], bool) or m["mask_pixels"] < 0):
            raise ReportError(f"{here}.mask_pixels must be a whole number >= 0; "
                              f"got {_kind(m['mask_pixels'])}")


def _comparison(c, at: str) -> None:
    if not isinstance(c, dict):
        raise ReportError(f"{at} must be a comparison (a table with scene, method and "
                          f"metrics); got {_kind(c)}")
    _string(c.get("scene"), f"{at}.scene", name=True)
    _string(c.get("method"), f"{at}.method", name=True)
    if "metrics" not in c:
        raise ReportError(f"{at} ({c['scene']} {c['method']}) has no 'metrics'")
    _metric_list(c["metrics"], f"{at}.metrics")
    _string(c.get("error"), f"{at}.error", optional=True)
    _string(c.get("not_judged"), f"{at}.not_judged", optional=True)
    _string(c.get("scene_hash"), f"{at}.scene_hash", optional=True)
    for key in ("visible", "budget"):
        part = c.get(key)
        if part is None:
            continue
        if not isinstance(part, dict):
            raise ReportError(f"{at}.{key} must be a table or null; got {_kind(part)}")
        inner = "metrics" if key == "visible" else "algorithm_metrics"
        if inner in part or key == "visible":
            _metric_list(part.get(inner), f"{at}.{key}.{inner}")
        reasons = "undefined_metrics" if key == "visible" else "undefined_algorithm_metrics"
        if part.get(reasons) is not None and not isinstance(part[reasons], dict):
            raise ReportError(f"{at}.{key}.{reasons} must be a table; got {_kind(part[reasons])}")
    if "resolution" in c:
        r = c["resolution"]
        if not (isinstance(r, list) and len(r) == 2 and all(
                isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in r)):
            raise ReportError(f"{at}.resolution must be [width, height], whole numbers > 0; "
                              f"got {_kind(r)}")
    for key in ("scene_params", "settings", "reference", "timing", "images",
                "undefined_metrics"):
        if c.get(key) is not None and not isinstance(c[key], dict):
            raise ReportError(f"{at}.{key} must be a table; got {_kind(c[key])}")
    if "timing" in c and not isinstance(c["timing"], dict):  # JUnit reads its method_ms
        raise ReportError(f"{at}.timing must be a table; got {_kind(c['timing'])}")
    if isinstance(c.get("timing"), dict) and "method_ms" in c["timing"]:
        _number(c["timing"]["method_ms"], f"{at}.timing.method_ms", low=0)
    if "nulls" in c:
        _nulls(c["nulls"], f"{at}.nulls")


def _nulls(nulls, at: str) -> None:
    import metrics

    if not isinstance(nulls, dict):
        raise ReportError(f"{at} must be a table of broken outputs; got {_kind(nulls)}")
    for name, null in nulls.items():
        here = f"{at}.{name}"
        if not isinstance(null, dict):
            raise ReportError(f"{here} must be a table; got {_kind(null)}")
        if not isinstance(null.get("equals_output", False), bool):
            raise ReportError(f"{here}.equals_output must be true or false; "
                              f"got {_kind(null['equals_output'])}")
        for against, values in null.items():
            if against == "equals_output":
                continue
            if not isinstance(values, dict):
                raise ReportError(f"{here}.{against} must be a table of metric values; "
                                  f"got {_kind(values)}")
            for metric, v in values.items():
                # a null's values decide which broken outputs count as caught: an impossible
                # one (a negative RMSE) turned caught outputs into "blind" ones
                if metric not in metrics.METRICS:
                    raise ReportError(f"{here}.{against}: metric must be one of "
                                      f"{', '.join(metrics.METRICS)}; got {metric!r}")
                _number(v, f"{here}.{against}.{metric}", allow_none=True,
                        allow_inf=metric == "psnr")
                low, high = metrics.VALUE_RANGE[metric]
                if isinstance(v, (int, float)) and not low <= v <= high:
                    raise ReportError(f"{here}.{against}.{metric} must lie in "
                                      f"[{low:g}, {high:g}]; got {v!r}")


def stable_view(report: dict) -> dict:
    """The report without its volatile fields (for byte-stability checks)."""
    out = {k: v for k, v in report.items() if k != "generated"}
    out["comparisons"] = [{k: v for k, v in c.items() if k not in VOLATILE_RECORD_FIELDS}
                          for c in report["comparisons"]]
    return out


def find(report: dict, scene: str, method: str) -> dict | None:
    for c in report["comparisons"]:
        if c["scene"] == scene and c["method"] == method:
            return c
    return None
