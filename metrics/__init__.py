"""Image metrics for ssgi-validate: numpy-only and renderer-agnostic.

Takes a reference (mean + variance layers) and a test image and says how far
apart they are (:mod:`.image`, :mod:`.flip`), how much of that is the
reference's own noise (:mod:`.noise`), and, for GI, how much energy a
screen-space method could never have had (:mod:`.gi`). It imports none of
``renderer``, ``groundtruth``, ``scenes`` or ``reports``.
"""

from .errors import MetricInputError
from .evaluate import defined_metrics, evaluate, metric_defaults
from .flip import (HDR_NUM_EXPOSURES, HDR_START_EXPOSURE, HDR_STOP_EXPOSURE, PPD, TONEMAPPER,
                   flip_hdr, flip_hdr_map, flip_ldr, flip_ldr_map, hdr_parameters)
from .gi import (BLAME_MIN_FRACTION, LUMINANCE_WEIGHTS, REL_ENERGY_THRESHOLD, SUM_TOLERANCE,
                 BlameFractions, blame_fraction_maps, blame_fractions, blame_masks, energy,
                 error_by_mask, far_field_share, fraction_map, hidden_loss,
                 method_error_vs_visible, offscreen_loss)
from .image import (RELMSE_EPSILON, SSIM_GAUSSIAN_WIN_SIZE, SSIM_WIN_SIZE, default_data_range, default_peak, mean_bias,
                    mean_difference, mse, psnr, relative_squared_error_map, relmse, rmse,
                    squared_error_map, ssim)
from .noise import (DEFAULT_DRAWS, DEFAULT_MARGIN, DEFAULT_SEED, mean_and_variance_of_mean,
                    monte_carlo_floor, noise_floor, require_converged)
from .registry import (DEFAULT_METRICS, FLOOR_NOISE_POWER, LOWER_IS_BETTER, METRICS, SIGNED_METRICS, USEFUL_MIN,
                       VACUOUS_MAX, VALUE_RANGE, bound_problem, check_metric_names, error_form,
                       get_metric, within_threshold)
from .result import MetricResult

__all__ = [
    "MetricInputError", "defined_metrics", "evaluate", "metric_defaults",
    "PPD", "HDR_START_EXPOSURE", "HDR_STOP_EXPOSURE", "HDR_NUM_EXPOSURES", "TONEMAPPER",
    "flip_hdr", "flip_hdr_map", "flip_ldr", "flip_ldr_map", "hdr_parameters",
    "BLAME_MIN_FRACTION", "LUMINANCE_WEIGHTS", "REL_ENERGY_THRESHOLD", "SUM_TOLERANCE",
    "BlameFractions", "blame_fraction_maps", "blame_fractions", "blame_masks", "energy",
    "error_by_mask", "far_field_share", "fraction_map", "hidden_loss",
    "method_error_vs_visible", "offscreen_loss",
    "RELMSE_EPSILON", "SSIM_GAUSSIAN_WIN_SIZE", "SSIM_WIN_SIZE", "default_data_range", "default_peak", "mean_bias",
    "mean_difference", "mse", "psnr", "relative_squared_error_map", "relmse", "rmse",
    "squared_error_map", "ssim",
    "DEFAULT_DRAWS", "DEFAULT_MARGIN", "DEFAULT_SEED", "mean_and_variance_of_mean",
    "monte_carlo_floor", "noise_floor", "require_converged",
    "DEFAULT_METRICS", "FLOOR_NOISE_POWER", "LOWER_IS_BETTER", "METRICS", "SIGNED_METRICS", "USEFUL_MIN",
    "VACUOUS_MAX", "VALUE_RANGE", "bound_problem", "check_metric_names",
    "error_form", "get_metric", "within_threshold",
    "MetricResult",
]
