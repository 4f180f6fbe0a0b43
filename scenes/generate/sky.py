"""A clear-sky HDR environment map, lat-long as Mitsuba's ``envmap`` reads it.

Mitsuba looks a direction v (local frame, +y up) up at column u W - 1/2 with
u = atan2(v.x, -v.z) / 2pi and at row acos(v.y) / pi (H - 1): columns are texel centres, rows
run from the zenith (row 0) to the nadir (row H - 1). The map is built on exactly those
directions so what is drawn here is what Mitsuba shows.

Radiance: a sky brightening from a deep blue zenith to a pale horizon with a circumsolar glow;
below the horizon the light a grey-brown ground of albedo GROUND_ALBEDO sends back; a sun disk
SUN_RADIUS_DEG wide whose irradiance on a horizontal plane is SUN_TO_SKY times the sky's. A clear
day measures 3-8 (direct horizontal / diffuse horizontal); 4 gives shadows with a clear edge and
sky light that still fills them.
"""
from __future__ import annotations

import numpy as np

SIZE = (256, 128)  # (W, H): 1.4 degrees per texel, so the sun disk covers a few texels
SUN_ELEVATION_DEG = 35.0
SUN_AZIMUTH_DEG = 90.0  # phi of the sun in the map's frame: 90 is the map's +x direction
SUN_RADIUS_DEG = 1.5  # angular radius (the real sun: 0.27; wider keeps the penumbrae resolvable)
SUN_TO_SKY = 4.0
SUN_COLOUR = np.array([1.0, 0.92, 0.8])
ZENITH, HORIZON = np.array([0.18, 0.32, 0.75]), np.array([0.75, 0.85, 1.0])
GROUND_ALBEDO = np.array([0.2, 0.17, 0.13])


def direction(phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Local direction of map angles: theta from +y, phi = atan2(x, -z)."""
    return np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)


def sun_direction() -> np.ndarray:
    return direction(np.radians(SUN_AZIMUTH_DEG), np.radians(90.0 - SUN_ELEVATION_DEG))


def texel_grid(w: int, h: int):
    """(directions (H, W, 3), solid angle of each texel (H, W)) on Mitsuba's lookup grid."""
    phi = 2 * np.pi * (np.arange(w) + 0.5) / w
    theta = np.pi * np.arange(h) / (h - 1)
    ph, th = np.meshgrid(phi, theta, indexing="xy")
    d_theta = np.pi / (h - 1)
    # Rows sit on the poles, so the first and last rows cover half a row each.
    lo, hi = np.clip(th - d_theta / 2, 0, np.pi), np.clip(th + d_theta / 2, 0, np.pi)
    return direction(ph, th), (2 * np.pi / w) * (np.cos(lo) - np.cos(hi))


def sky_map() -> np.ndarray:
    """(H, W, 3) float radiance of the map."""
    w, h = SIZE
    d, d_omega = texel_grid(w, h)
    elevation = np.arcsin(np.clip(d[..., 1], -1, 1))
    sun = sun_direction()
    gamma = np.arccos(np.clip(d @ sun, -1, 1))  # angle to the sun
    t = np.exp(-np.maximum(elevation, 0) * 3.0)[..., None]
    sky = (ZENITH * (1 - t) + HORIZON * t) * (1 + 1.5 * np.exp(-gamma / 0.3))[..., None]
    up = d[..., 1] > 0
    cos_up = np.maximum(d[..., 1], 0)
    sky_irradiance = np.sum((sky * (d_omega * cos_up)[..., None])[up], axis=0)

    radius, texel = np.radians(SUN_RADIUS_DEG), 2 * np.pi / w
    cover = np.clip((radius + texel / 2 - gamma) / texel, 0, 1)  # a soft edge one texel wide
    sun_weight = np.sum(cover * d_omega * cos_up)
    lum = np.array([0.2126, 0.7152, 0.0722])
    sun_radiance = SUN_COLOUR * (SUN_TO_SKY * float(sky_irradiance @ lum)
                                 / (sun_weight * float(SUN_COLOUR @ lum)))
    image = sky + cover[..., None] * sun_radiance
    total = sky_irradiance + sun_radiance * sun_weight
    ground = GROUND_ALBEDO * total / np.pi
    below = np.clip(-elevation / np.radians(2.0), 0, 1)[..., None]  # a 2-degree haze band
    image = image * (1 - below) + ground * below
    return image.astype(np.float32)


def horizontal_irradiance(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sun, sky) irradiance on an upward plane, RGB, as the map holds it (for the report and
    the tests: the ratio of their luminances is SUN_TO_SKY)."""
    h, w = image.shape[:2]
    d, d_omega = texel_grid(w, h)
    gamma = np.arccos(np.clip(d @ sun_direction(), -1, 1))
    in_sun = gamma < np.radians(SUN_RADIUS_DEG) + 2 * np.pi / w
    weight = (d_omega * np.maximum(d[..., 1], 0))[..., None] * image
    return weight[in_sun].sum(axis=0), weight[~in_sun].sum(axis=0)
