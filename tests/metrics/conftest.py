"""Shared fixtures for the metrics tests: small deterministic images."""

import numpy as np
import pytest


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def rgb_pair(rng):
    """A 24x20 HDR-ish RGB reference and a noisy, non-negative test image."""
    ref = rng.uniform(0.0, 2.0, size=(24, 20, 3))
    test = np.clip(ref + rng.normal(0.0, 0.05, size=ref.shape), 0.0, None)
    return ref, test
