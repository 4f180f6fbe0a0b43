"""JUnit XML view: one test case per scene x method, a failure per failed bound (or broken
output the bounds let through, or a comparison with no bound that the check fails: a crash,
or any without --allow-ungated), skipped where no bound names a comparison the check passes."""
from __future__ import annotations

import xml.etree.ElementTree as ET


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
    ET.indent(suite)
    return ET.tostring(suite, encoding="unicode", xml_declaration=True) + "\n"
