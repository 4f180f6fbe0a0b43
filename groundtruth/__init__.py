"""Mitsuba 3 references: components, blame AOVs, variance, content-addressed cache.

Components (:data:`COMPONENTS`):

``full``
    Mitsuba's ``path`` integrator with ``max_depth`` from the scene's integrator (or the
    ``max_depth`` argument).
``direct``
    ``path`` with ``max_depth=2``: emission seen by the camera plus, at the first hit, emitter
    sampling (shadow ray, delta lights included) and BSDF sampling that hits an emitter,
    combined with the power heuristic. That is exactly "emitted + direct light at the first
    hit". Mitsuba's ``direct`` integrator estimates the same quantity but with its own sample
    budget split (``emitter_samples``/``bsdf_samples``) and weighting; ``path`` at depth 2 is
    the same code path that ``full`` runs for its first vertex, so ``direct`` and ``full``
    differ only by the light after one or more bounces.
``ao``
    :mod:`groundtruth.integrators` ``ssgi_ao``: cosine-weighted visibility within radius r of
    the first hit (1 = unoccluded, background 0), r from ``SceneInfo.method_params['radius']``.
``indirect1``
    ``ssgi_indirect1``: one bounce p -> q with q lit by direct light only, split by lobe,
    blame and distance into the layers of :mod:`groundtruth.layers`.

Each component is rendered at a pixel *footprint* (:mod:`groundtruth.footprint`): ``area``
(Mitsuba's box-filtered pixel, the default) or ``centre`` (rays through pixel centres, what a
rasterizer samples; what :func:`reports.compare.compare` asks for).

Every reference is K independent passes (default 8) whose mean and variance of the mean are
stored per layer in one EXR (:mod:`groundtruth.exr`) in a content-addressed cache
(:mod:`groundtruth.cache`). Entry point: :func:`get_reference`.
"""
from scenes.mitsuba_variant import VariantWarning, choose_variant, mitsuba

from .cache import CACHE_FORMAT_VERSION, Cache, CacheWarning, cache_key, default_cache_dir
from .footprint import DEFAULT_FOOTPRINT, FOOTPRINTS, check_footprint
from .integrators import DEPTH_TOLERANCE
from .layers import (BLAMES, COMPONENTS, DISTANCES, LOBES, indirect1_names, layer_names,
                     mean_channels, variance_channels)
from .reference import Reference, get_reference
from scenes.registry import DEFAULT_RADIUS

from .render import DEFAULT_PASSES, DEFAULT_SPP, MAX_SPP

__all__ = ["get_reference", "Reference", "COMPONENTS", "LOBES", "BLAMES", "DISTANCES",
           "indirect1_names", "layer_names", "mean_channels", "variance_channels",
           "DEFAULT_SPP", "DEFAULT_PASSES", "DEFAULT_RADIUS", "MAX_SPP", "DEPTH_TOLERANCE",
           "FOOTPRINTS", "DEFAULT_FOOTPRINT", "check_footprint", "CACHE_FORMAT_VERSION",
           "Cache", "CacheWarning", "cache_key", "default_cache_dir",
           "VariantWarning", "choose_variant", "mitsuba"]
