"""The error budget: a method's total signed error split into named causes that add up exactly.

The budget walks a chain of references, each one step closer to what the method computes
(DESIGN.md, "Ground truth components")::

    reference (box-filtered pixel) -> pixel-centre reference            footprint
      -> the part within the radius (radius methods only)                beyond_radius
      -> without the off-screen senders                                  offscreen
      -> without the hidden senders (= the visible part)                 hidden
      -> the screen's own radiance for those senders (screen-bound)      sender
      -> the method's output                                             algorithm

Each term is the difference of two consecutive images of the chain, so the terms telescope:
per pixel and in mean radiance they sum to ``method - reference`` up to float64 rounding, for
any images at all. That the terms mean what they say rests on the chain's images being the
right layers, and on the visible link it reaches by subtraction (near - offscreen - hidden)
landing on the reference's stored visible layer: a reference whose layers do not partition so
(a damaged cache entry, an integrator defect) raises :class:`BudgetError`, and the comparison
fails, rather than let the sender or algorithm term take up the difference. A
link the comparison lacks (no box-filtered reference; a method without blame layers such as
SSAO or the direct parity check) drops out, and the chain is one step shorter. The algorithm
term is the only one a screen-space method can improve; it is stated against its noise floor,
the error the screen-bound layer's own Monte Carlo noise would give.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import metrics
from metrics.reduce import stable_mean

#: Budget terms in chain order, with what each says.
TERMS = {
    "footprint": "box-filtered pixel against the pixel centre the rasterizer samples",
    "beyond_radius": "light from senders (or blocked by occluders) farther than the method's "
                     "radius",
    "offscreen": "light from senders (or blocked by occluders) outside the frame",
    "hidden": "light from senders (or blocked by occluders) inside the frame but hidden from "
              "the camera",
    "sender": "what the sender sends toward p against what the screen holds for it",
    "algorithm": "the method against the best it could do with the screen it has (methods "
                 "without a split, SSAO, GTAO and direct: against the whole reference)",
}
#: The box-filtered reference only feeds the footprint term (no bound, no metric reads it), so
#: it is rendered with this share of the comparison's --spp, or of the component's default (not
#: of the sample plan's count, which only the gate's bounds justify): its mean is as unbiased,
#: its noise is stated as the term's floor, and a cold report does not pay for a second full
#: render.
FOOTPRINT_SPP_SHARE = 0.25


def footprint_spp(component: str, spp: int | None) -> int:
    """Samples per pixel of the box-filtered reference beside a comparison at ``spp``."""
    from groundtruth.samples import DEFAULT_PASSES, DEFAULT_SPP

    base = DEFAULT_SPP[component] if spp is None else spp
    return max(DEFAULT_PASSES, int(base * FOOTPRINT_SPP_SHARE))


#: How close the chain's visible link must be to the stored visible layer (the largest pixel
#: difference over the reference's peak): the layers are stored in float32 (each part rounded
#: to ~6e-8 of its value), their sums are taken in float64. The library's largest is 1.3e-7
#: (env-interior ssdo-do).
VISIBLE_TOLERANCE = 1e-5


class BudgetError(RuntimeError):
    """The reference's layers do not partition as the chain needs (near - offscreen - hidden is
    not its visible layer): a budget from them would put the difference into a named term."""


#: How close the terms' sum must be to the total signed error (relative to the larger of the
#: total and the reference's mean): the chain telescopes, so only float64 rounding is left.
SUM_TOLERANCE = 1e-6


@dataclass
class Link:
    """One image of the chain: the reference it stands for, and where it came from."""
    name: str  # the term that ends at this image
    image: np.ndarray


def _f64(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64)


def chain(*, area, centre, near=None, offscreen=None, hidden=None,
          screen=None) -> tuple[np.ndarray, list[Link]]:
    """(the chain's first image, the images after it) for the links that exist.

    ``area`` is the box-filtered reference of the compared layer (None: the chain starts at the
    pixel centre); ``centre`` the pixel-centre one; ``near`` its part within the radius;
    ``offscreen`` / ``hidden`` the parts to remove next (restricted to near senders for a
    radius method); ``screen`` the screen-bound layer. Each is an (H, W, 3) image."""
    links = []
    if area is not None:
        links.append(Link("footprint", _f64(centre)))
    current = _f64(centre)
    if near is not None:
        current = _f64(near)
        links.append(Link("beyond_radius", current))
    if offscreen is not None:
        current = current - _f64(offscreen)
        links.append(Link("offscreen", current))
    if hidden is not None:
        current = current - _f64(hidden)
        links.append(Link("hidden", current))
    if screen is not None:
        links.append(Link("sender", _f64(screen)))
    return _f64(area if area is not None else centre), links


def budget(start: np.ndarray, output: np.ndarray, links: list[Link], *,
           algorithm_floor: float | None = None) -> dict:
    """The terms of ``output - start`` along ``links`` (see :func:`chain`), as JSON data: each
    term's mean radiance (signed) and the RMSE of its image, the total, and the residual of the
    terms' sum against the total (relative to the largest of the total's, the start's and
    each term's mean)."""
    start = _f64(start)
    out = _f64(output)
    images = [start] + [link.image for link in links] + [out]
    names = [link.name for link in links] + ["algorithm"]
    terms = []
    for name, a, b in zip(names, images[:-1], images[1:]):
        d = b - a
        terms.append({"name": name, "mean": stable_mean(d),
                      "rmse": float(np.sqrt(stable_mean(np.square(d))))})
    total = out - start
    total_mean = stable_mean(total)
    residual = abs(math.fsum(t["mean"] for t in terms) - total_mean)
    # The terms' own sizes too: where reference and output are both black the total and start
    # are 0 while the links between them are not, and their rounding (1e-16) divided by a
    # 1e-30 floor read as a budget that missed by 1e14.
    scale = max(abs(total_mean), abs(stable_mean(start)), *(abs(t["mean"]) for t in terms),
                1e-30)
    if algorithm_floor is not None:
        terms[-1]["noise_floor"] = float(algorithm_floor)
    return {"against": "area" if names[0] == "footprint" else "centre",
            "terms": terms,
            "total": {"mean": total_mean, "rmse": float(np.sqrt(stable_mean(np.square(total))))},
            "sum_residual": residual / scale}


#: The metrics of the method against a layer of the reference it can reach (the visible part,
#: the screen-bound layer), where they are defined (mean_bias: a layer with light).
LAYER_METRICS = ("rmse", "relmse", "mean_bias")


def algorithm_metrics(screen: np.ndarray, variance: np.ndarray, output: np.ndarray,
                      names=LAYER_METRICS) -> tuple[list[dict], dict]:
    """The method against its screen-bound layer (the algorithm's own error), with floors;
    and {metric: why it is undefined there} for the others of ``names``."""
    defined, undefined = metrics.defined_metrics(names, screen)
    return ([r.to_dict() for r in metrics.evaluate(screen, variance, output,
                                                    metrics=list(defined))], undefined)


def of_comparison(ms, ref, ref_area, output: np.ndarray) -> tuple[dict, tuple | None]:
    """The budget of one comparison: ``ms`` its :class:`renderer.registry.Method`, ``ref`` the
    pixel-centre reference, ``ref_area`` the box-filtered one (None: no footprint term).

    Returns (the budget's JSON data, (screen-bound image, its variance) or None)."""
    from .images import as_rgb as rgb

    layer = lambda name: rgb(ref.layer(name))  # noqa: E731
    area = None if ref_area is None else rgb(ref_area.layer(ms.reference))
    centre = layer(ms.reference)
    if ms.blame is None and ms.chain is None:
        start, links = chain(area=area, centre=centre)
        # No blame split (AO, direct light): the algorithm term is the method against the
        # reference itself, so its floor is the reference's own.
        floor = metrics.noise_floor("rmse", centre, rgb(ref.variance(ms.reference)))
        out = budget(start, output, links, algorithm_floor=floor)
        _footprint_floor(out, ms, ref, ref_area)
        return out, None
    p = ms.blame or ms.chain
    near = ".near" if ms.uses_radius else ""
    # Without a screen-bound layer (environment methods) the chain ends at the visible part:
    # the algorithm term is then the method against what its visible occluders allow.
    screen_name = ms.screen or ms.visible
    screen, screen_var = layer(screen_name), rgb(ref.variance(screen_name))
    start, links = chain(area=area, centre=centre, near=layer(f"{p}.near") if near else None,
                         offscreen=layer(f"{p}.offscreen{near}"),
                         hidden=layer(f"{p}.hidden{near}"),
                         screen=screen if ms.screen else None)
    floor = metrics.noise_floor("rmse", screen, screen_var)
    out = budget(start, output, links, algorithm_floor=floor)
    _footprint_floor(out, ms, ref, ref_area)
    out["screen_layer"] = screen_name
    # The chain reaches the visible part by subtraction; that it lands on the stored visible
    # layer (to float32 rounding of the sums) is what makes the terms mean what they say.
    visible = next(link.image for link in links if link.name == "hidden")
    stored = _f64(layer(ms.visible))
    scale = max(float(np.abs(_f64(centre)).max()), 1e-30)
    out["visible_residual"] = float(np.abs(visible - stored).max()) / scale
    if not out["visible_residual"] <= VISIBLE_TOLERANCE:  # NaN included
        offscreen, hidden = f"{p}.offscreen{near}", f"{p}.hidden{near}"
        raise BudgetError(
            f"the reference's layers do not partition: {p}{near} - {offscreen} - {hidden} "
            f"differs from {ms.visible} by {out['visible_residual']:.3g} of its peak (at most "
            f"{VISIBLE_TOLERANCE:g}); its cache entry ({ref.meta.get('key', '?')[:12]}) is "
            f"damaged or its integrator wrong: render it again (ssgi reference "
            f"{ref.meta.get('scene', 'SCENE')} --component {ms.component} --force, with the "
            "comparison's --res and --spp)")
    out["algorithm_metrics"], undefined = algorithm_metrics(screen, screen_var, output)
    if undefined:
        out["undefined_algorithm_metrics"] = undefined
    return out, (screen, screen_var)


def _footprint_floor(out: dict, ms, ref, ref_area) -> None:
    """The footprint term's RMSE from the two references' noise were they independent:
    sqrt(mean(var_centre + var_area)). Both are rendered with the same seed, and where their
    counts per pass agree (the plan's direct references at 64 spp and their box-filtered ones,
    grazing's and hard-degenerate's indirect1 at 512) they draw the same samples (the centre
    sensor spends the sampler's dimensions as the scene's sensor does): their difference is then
    far less noisy (identical in most smooth pixels), and this floor is an upper bound of the
    term's noise, not its value. Kept so, because shared samples measure the footprint's effect
    more precisely than independent ones would; the floor a paired estimate needs (the passes'
    differences) is not stored."""
    if ref_area is None:
        return
    v = _f64(ref.variance(ms.reference)) + _f64(ref_area.variance(ms.reference))
    out["terms"][0]["noise_floor"] = float(np.sqrt(stable_mean(v)))
