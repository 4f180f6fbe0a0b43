"""The constants of ``ssgi bench --compare``'s rule (:mod:`reports.bench_compare`), here
without imports so that the CLI's help text states them without loading the comparison."""

#: The chance that two runs of the same code on the same quiet machine flag some timing.
ALPHA = 0.05
#: The smallest change that counts: the same code on the same quiet machine moves its timings
#: by a few percent between sessions (load, clocks, caches) that no run's own repeats see.
MIN_CHANGE = 0.05
