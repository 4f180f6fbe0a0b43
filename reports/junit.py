"""JUnit XML view: one test case per scene x method, a failure per failed bound (or broken
output the bounds let through, a regression against the report's baseline, or a comparison
with no bound that the check fails: a crash, or any without --allow-ungated), skipped where no
bound names a comparison the check passes. Text that XML 1.0 cannot hold (control characters
of an exception's message) is written escaped: it had made the file unreadable."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET

_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _xml_text(text: str) -> str:
    return _NOT_XML.sub(lambda m: f"\\x{ord(m.group()):02x}" if ord(m.group()) < 0x100
                        else f"\\u{ord(m.group()):04x}", text)


def _clean(element: ET.Element) -> None:
    for e in element.iter():
        e.attrib.update({k: _xml_text(v) for k, v in e.attrib.items()})
        if e.text:
            e.text = _xml_text(e.text)


def failed_run(message: str) -> str:
    """The file of a check that failed before it judged a comparison (no bound judges one):
    one failed case, so that a CI job never shows the last run's file in its place."""
    suite = ET.Element("testsuite", name="ssgi-check", tests="1", failures="1", errors="0",
                       skipped="0")
    case = ET.SubElement(suite, "testcase", classname="ssgi-check", name="check", time="0")
    ET.SubElement(case, "failure", message=message).text = message
    _clean(suite)
    ET.indent(suite)
    return ET.tostring(suite, encoding="unicode", xml_declaration=True) + "\n"


def render(report: dict, outcomes: list) -> str:
    by_case: dict[tuple[str, str], list] = {}
    for c in report["comparisons"]:
        by_case.setdefault((c["scene"], c["method"]), [])
    for o in outcomes:
        by_case.setdefault(o.pair, []).append(o)
    failures = sum(1 for os_ in by_case.values() if any(not o.passed for o in os_))
    skipped = sum(1 for os_ in by_case.values() if not [o for o in os_ if o.bound is not None
                                                        or not o.passed])
    suite = ET.Element("testsuite", name="ssgi-check", tests=str(len(by_case)),
                       failures=str(failures), errors="0", skipped=str(skipped))
    for (scene, method), os_ in sorted(by_case.items()):
        rec = next((c for c in report["comparisons"]
                    if c["scene"] == scene and c["method"] == method), None)
        seconds = 0.0 if rec is None else rec.get("timing", {}).get("method_ms", 0.0) / 1e3
        case = ET.SubElement(suite, "testcase", classname=scene, name=method,
                             time=f"{seconds:.6f}")
        bad = [o for o in os_ if not o.passed]
        if rec is not None and not [o for o in os_ if o.bound is not None or not o.passed]:
            ET.SubElement(case, "skipped", message="no bound names this comparison")
        if bad:
            f = ET.SubElement(case, "failure", message="; ".join(o.message for o in bad))
            f.text = "\n".join(o.message + (f"\n  reason for the bound: {o.bound.reason}"
                                             if o.bound is not None else "") for o in bad)
        elif os_:  # passed bounds, and broken outputs the gate is blind to: shown, not failed
            out = ET.SubElement(case, "system-out")
            out.text = "\n".join(("blind: " if o.blind else "") + o.message for o in os_)
    _clean(suite)
    ET.indent(suite)
    return ET.tostring(suite, encoding="unicode", xml_declaration=True) + "\n"
