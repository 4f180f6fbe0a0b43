"""Comparisons, sweeps, benchmarks, thresholds and their views; the ``ssgi`` CLI."""
