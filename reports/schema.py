"""The report's JSON data model: versioned; HTML, Markdown and JUnit are views of it.

Volatile fields (timestamps, timings, the machine) live under ``generated`` and each record's
``timing``; :func:`stable_view` drops them, and what is left is byte-stable for the same inputs.
"""
from __future__ import annotations

import json
from pathlib import Path

from scenes import atomic
from scenes.errors import InputError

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
    """Atomically (:func:`scenes.atomic.write_text`); the folder must exist."""
    return atomic.write_text(path, text)


def read_user_file(path: Path, what: str) -> str:
    """The text of a file the user named; a missing or unreadable one is one clear error."""
    try:
        return Path(path).read_text()
    except FileNotFoundError:
        raise ReportError(f"{what} {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ReportError(f"{what} {path} cannot be read: {exc}") from None


def load(path: Path) -> dict:
    path = Path(path)
    text = read_user_file(path, "report")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ReportError(f"report {path} is not valid JSON: {exc.msg} at line {exc.lineno}") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise ReportError(f"{path} is not an ssgi report (schema must be {SCHEMA!r})")
    if data.get("schema_version") != SCHEMA_VERSION:
        raise ReportError(f"{path}: schema_version must be {SCHEMA_VERSION}; "
                          f"got {data.get('schema_version')!r}")
    if not isinstance(data.get("comparisons"), list):
        raise ReportError(f"{path}: 'comparisons' must be a list")
    return data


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
