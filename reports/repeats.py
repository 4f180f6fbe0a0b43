"""How many timed renders a report makes (imported by the CLI's help, so kept light)."""
from __future__ import annotations

#: Timed renders per value of each method's main cost knob (``Method.knob``), which the report
#: times against the same reference so that its speed-against-error plot shows the method's
#: settings beside Mitsuba's curve (after a warm-up where one is due): a trend, not a benchmark.
KNOB_REPEATS = 1

#: Timed renders per comparison (``ssgi report --repeats``), after a warm-up where one is due.
#: Measured on the library at 128x128, warm, two whole reports each way: the comparisons'
#: output seconds differ between two reports by a median of 15 % (90th percentile 33 %) at 3
#: repeats and 11 % (29 %) at 1. Over the four pairings of a 1-repeat with a 3-repeat report
#: the geometric means of the ratios are 0.91 to 1.00, as the two 3-repeat reports differ from
#: each other by 0.94: a report's timings move with the run, not with the repeats inside it,
#: so a median of 3 bought nothing for 3.2 to 6.2 s of each report; ``ssgi bench`` is where
#: timings are measured (repeats spread over the run, medians, the spread stated).
REPORT_REPEATS = 1
