"""Test helpers: sub-pixel ray casting with Mitsuba's own camera, statistics, the CLI."""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenes.mitsuba_variant import mitsuba

SSGI_BIN = Path(sys.executable).with_name("ssgi")
REPO = Path(__file__).resolve().parents[2]


@dataclass
class Hits:
    """Sub-pixel camera rays: arrays shaped (H, W, n*n[, 3])."""

    valid: np.ndarray
    p: np.ndarray
    n: np.ndarray  # geometric normal
    d: np.ndarray  # ray direction



def _vec(v, shape):
    return np.stack([np.array(v.x), np.array(v.y), np.array(v.z)], axis=-1).reshape(shape + (3,))


def trace(loaded, origins: np.ndarray, dirs: np.ndarray) -> Hits:
    """Intersect rays (..., 3) with the loaded Mitsuba scene."""
    mi = mitsuba()
    shape = origins.shape[:-1]
    o, d = origins.reshape(-1, 3), dirs.reshape(-1, 3)
    ray = mi.Ray3f(mi.Point3f(o[:, 0], o[:, 1], o[:, 2]), mi.Vector3f(d[:, 0], d[:, 1], d[:, 2]))
    si = loaded.mitsuba.ray_intersect(ray)
    return Hits(np.array(si.is_valid()).reshape(shape), _vec(si.p, shape), _vec(si.n, shape),
                dirs.copy())


def camera_hits(loaded, n: int = 4) -> Hits:
    """The first hits of an n x n grid of camera rays inside each pixel (Mitsuba's own camera)."""
    mi = mitsuba()
    w, h = loaded.resolution
    offs = (np.arange(n) + 0.5) / n
    ys, xs = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    u = (xs[..., None, None] + offs[None, None, None, :]) / w
    v = (ys[..., None, None] + offs[None, None, :, None]) / h
    u, v = np.broadcast_to(u, (h, w, n, n)).ravel(), np.broadcast_to(v, (h, w, n, n)).ravel()
    sensor = loaded.mitsuba.sensors()[0]
    ray, _ = sensor.sample_ray(0.0, 0.5, mi.Point2f(u, v), mi.Point2f(0.5, 0.5))
    shape = (h, w, n * n)
    o, d = _vec(ray.o, shape), _vec(ray.d, shape)
    return trace(loaded, o, d)


def erode(mask: np.ndarray) -> np.ndarray:
    """Pixels of ``mask`` whose 4 neighbours are in it too."""
    m = mask.copy()
    m[1:, :] &= mask[:-1, :]
    m[:-1, :] &= mask[1:, :]
    m[:, 1:] &= mask[:, :-1]
    m[:, :-1] &= mask[:, 1:]
    m[0, :] = m[-1, :] = m[:, 0] = m[:, -1] = False
    return m


def z_of_mean(value: np.ndarray, expected: np.ndarray, variance: np.ndarray) -> float:
    """Deviation of the mean over some pixels (N, 3), in standard errors of that mean.

    Pixels are independent (box filter), but a pixel's R, G and B come from the same paths and
    are correlated (identical in a grey scene), so each pixel's channel mean gets the
    worst-case standard error, the mean of its channels' (exact for perfect correlation).
    """
    value = np.asarray(value, np.float64).reshape(-1, 3).mean(axis=1)
    expected = np.asarray(expected, np.float64).reshape(-1, 3).mean(axis=1)
    se_pixel = np.sqrt(np.asarray(variance, np.float64).reshape(-1, 3)).mean(axis=1)
    n = value.size
    se = np.sqrt((se_pixel ** 2).sum()) / n
    dev = (value - expected).mean()
    if se == 0:
        return 0.0 if abs(dev) < 1e-6 else float("inf")
    return float(dev / se)


def run_ssgi(*args, env=None, timeout=300):
    full_env = dict(os.environ)
    full_env.pop("PYTEST_CURRENT_TEST", None)
    full_env.update(env or {})
    exe = [str(SSGI_BIN)] if SSGI_BIN.exists() else [sys.executable, "-c",
                                                     "from ssgi import main; main()"]
    return subprocess.run([*exe, *args], capture_output=True, text=True, timeout=timeout,
                          env=full_env, cwd=REPO)


def popen_ssgi(*args, env=None):
    full_env = dict(os.environ)
    full_env.pop("PYTEST_CURRENT_TEST", None)
    full_env.update(env or {})
    exe = [str(SSGI_BIN)] if SSGI_BIN.exists() else [sys.executable, "-c",
                                                     "from ssgi import main; main()"]
    return subprocess.Popen([*exe, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=full_env, cwd=REPO)


__all__ = ["camera_hits", "trace", "erode", "z_of_mean", "run_ssgi", "popen_ssgi"]


def ao_closed_form(h, r):
    """AO at distance h from an infinite perpendicular wall on an infinite floor, radius r: the
    cosine-weighted fraction of directions that do not reach the wall within r."""
    a = np.minimum(np.asarray(h, dtype=np.float64) / r, 1.0)
    return 1.0 - (np.arccos(a) - a * np.sqrt(1.0 - a * a)) / np.pi
