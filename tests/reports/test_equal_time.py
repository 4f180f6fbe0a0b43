"""The equal-time comparison's arithmetic: the Pareto front and its log-log interpolation."""
from __future__ import annotations

import math

import pytest

from reports.equal_time import at_time, front


def test_the_front_keeps_only_points_nothing_beats():
    pts = [{"seconds": 1.0, "rmse": 0.5}, {"seconds": 2.0, "rmse": 0.6},
           {"seconds": 3.0, "rmse": 0.2}, {"seconds": 0.5, "rmse": 0.9}]
    assert front(pts) == [(0.5, 0.9), (1.0, 0.5), (3.0, 0.2)]


def test_interpolation_is_log_log_and_holds_the_best_beyond_the_last_point():
    fr = [(1.0, 0.1), (4.0, 0.025)]  # RMSE ~ 1/t between them
    assert at_time(fr, 2.0) == pytest.approx(0.05)
    assert at_time(fr, 1.0) == pytest.approx(0.1)
    assert at_time(fr, 10.0) == 0.025  # more time than its costliest setting buys nothing more
    assert at_time(fr, 0.5) is None  # it cannot run that fast
    assert math.isclose(at_time([(1.0, 0.3)], 5.0), 0.3)
