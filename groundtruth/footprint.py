"""Where a reference's camera rays cross each pixel: its *footprint*.

``area``
    Mitsuba's own sampling: each sample's ray passes through a uniformly random point of the
    pixel and the box filter averages them, so the pixel is the mean radiance over its area.
    This is the scene's own sensor, untouched (the references from before footprints existed).
``centre``
    Every ray passes through the pixel centre, as a rasterizer samples; everything after the
    camera ray (light, BSDF and AO samples) stays random, so the passes' variance estimate is
    as honest as for ``area``. A silhouette or shadow edge inside a pixel is then not averaged
    away on one side only, and a comparison with a rasterizer measures the method, not the
    difference between a point sample and a pixel integral. The rays spread over
    :data:`CENTRE_SQUARE` (1/256 of a pixel), so that an edge through the centre itself is a
    mixture of its sides that rounding changes only within the sampling noise (see there).

The centre sensor wraps the scene's own Mitsuba sensor (every camera parameter is Mitsuba's)
and moves the film position sample into the square at the centre of the pixel it falls in
(the same point of the square as of the pixel, scaled down). The film is a new
``hdrfilm`` of the same size with a box filter: Mitsuba then accumulates each sample into the
pixel it was drawn for (``SamplingIntegrator::render_sample`` splats at the integer pixel for
a box filter), whatever filter the scene's film has, so pixels stay independent.
"""
from __future__ import annotations

import warnings

from scenes.errors import InputError

FOOTPRINTS = ("centre", "area")
#: What a reference is when nobody asks for a footprint: the pixel integral an image is.
#: Comparisons with the rasterizer ask for ``centre`` (:data:`reports.compare.FOOTPRINT`).
DEFAULT_FOOTPRINT = "area"
CENTRE_SENSOR_NAME = "ssgi_centre"
#: The ``centre`` rays cross a pixel in a square this wide (in pixels) around its centre, at
#: the point the sample's own film position takes in its pixel, scaled down: finer than the
#: subpixel grid rasterizers snap vertices to (8 bits in llvmpipe's and NVIDIA's; GL asks for
#: 4), so these are still the points a rasterizer samples. Not the exact centre, because an
#: edge can pass through centres exactly: cornell's ceiling and floor corners project onto the
#: image's diagonals, through (i + 0.5, i + 0.5) at any square size. A ray through such a
#: centre hits one wall or the other by rounding alone, so the reference depended on the CPU.
#: On an AVX-512 machine llvm_ad_rgb and scalar_rgb gave different walls at 39 pixels of
#: cornell's direct light at 128x128, by up to 0.46, and its gated mean bias was -0.00074
#: where the machine the bounds were measured on had -0.00049. In the square, such a pixel
#: takes each side in proportion (half each for an edge through the centre), as sampled, with
#: the sampling's noise in the passes' variance: at 128x128 and 64 spp the two variants then
#: differed there by at most 0.037, in the mean by 1.3e-6. Rounding still decides the side of
#: a sample that lands on the edge itself (the square holds about 2^9 float32 positions per
#: side at 128 pixels), a change within that noise. Off the edges the square changes next to
#: nothing: hard-near-mirror's direct relMSE against the rasterizer was 9.2e-15 at the exact
#: centres, 6.7e-14 over the square. Changing it changes every centre reference: bump
#: groundtruth.cache.CACHE_FORMAT_VERSION with it.
CENTRE_SQUARE = 2.0 ** -8

_registered: set[str] = set()


def check_footprint(value) -> str:
    if value not in FOOTPRINTS:
        raise InputError(f"footprint must be one of {', '.join(FOOTPRINTS)} (centre: rays "
                         f"through pixel centres; area: the box-filtered pixel); got {value!r}")
    return value


class SlowSensorWarning(UserWarning):
    """The centre sensor is Python code: the scalar variant calls it once per sample."""


def register(mi) -> None:
    """Register the centre sensor for the current variant (idempotent per variant)."""
    variant = mi.variant()
    if variant in _registered:
        return
    import drjit as dr

    class CentreSensor(mi.Sensor):
        def __init__(self, props):
            super().__init__(props)
            self.inner = props["inner"]
            w, h = self.film().crop_size()
            self.size = mi.ScalarVector2f(w, h)
            # Mitsuba maps a film position to [0, 1]^2 by this reciprocal
            # (SamplingIntegrator::render_sample): the same rounding.
            self.scale = 1.0 / self.size
            # The base Sensor asks for an aperture sample by default; the wrapped camera
            # decides, so the sampler's dimensions are spent as the scene's sensor spends them.
            self.m_needs_sample_3 = self.inner.needs_aperture_sample()
            self.m_to_world = self.inner.world_transform()

        def _centre(self, position):
            # A sample within float rounding of its pixel's edge (probability ~1e-6) may take
            # the neighbour's square, as Mitsuba's own sample position may cross that edge.
            film = position * self.size
            pixel = dr.floor(film)
            return (pixel + 0.5 + (film - pixel - 0.5) * CENTRE_SQUARE) * self.scale

        def sample_ray(self, time, wavelength, position, aperture, active=True):
            return self.inner.sample_ray(time, wavelength, self._centre(position), aperture,
                                         active)

        def sample_ray_differential(self, time, wavelength, position, aperture, active=True):
            return self.inner.sample_ray_differential(time, wavelength, self._centre(position),
                                                      aperture, active)

        def to_string(self):
            return f"CentreSensor[{self.inner}]"

    mi.register_sensor(CENTRE_SENSOR_NAME, lambda props: CentreSensor(props))
    _registered.add(variant)


def centre_sensor(sensor, *, pixel_format: str = "rgba"):
    """A sensor that shoots ``sensor``'s rays through pixel centres, into a box-filtered film of
    the same size (``pixel_format`` as ``hdrfilm``'s), with ``sensor``'s own sampler."""
    from scenes.mitsuba_variant import mitsuba

    mi = mitsuba()
    register(mi)
    w, h = (int(v) for v in sensor.film().crop_size())
    return mi.load_dict({
        "type": CENTRE_SENSOR_NAME, "inner": sensor,
        "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"},
                 "pixel_format": pixel_format},
        "sampler": sensor.sampler()})


def render_sensor(loaded, footprint: str):
    """What ``mi.render`` takes as ``sensor`` for ``footprint``: the scene's own sensor (its
    index, 0) for ``area``, the centre sensor around it for ``centre``."""
    check_footprint(footprint)
    if footprint == "area":
        return 0
    from scenes.mitsuba_variant import mitsuba

    mi = mitsuba()
    if mi.variant().startswith("scalar"):
        warnings.warn(f"{mi.variant()} calls the Python centre sensor once per sample (slow); "
                      "the llvm/cuda variants call it once per pass", SlowSensorWarning,
                      stacklevel=3)
    return centre_sensor(loaded.mitsuba.sensors()[0])
