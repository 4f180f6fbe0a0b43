"""Samples per pixel of the library's pixel-centre references where the gate needs fewer than the
component's default (:data:`groundtruth.samples.DEFAULT_SPP`).

A reference's noise enters a gated bound only through its noise floor: a bound is the measured
value plus the largest of 25 % of it and 3 noise floors (``reports/thresholds.toml``). Where 3
floors are far below that 25 %, the samples that put them there buy the gate nothing, yet they
are most of a cold report's time (indirect1 at 2048 spp). ``spp_plan.toml`` beside this module
lists, per built-in scene and component, the fewer samples at which every gated bound on that
reference still has its 3 floors within its 25 % term, each entry with its reason. It is
proposed from a measured report by ``python -m reports.spp_plan`` and reviewed like the bounds.

The plan applies only where it was measured: a built-in scene (not a file of the same name)
at its default parameters, its library film size and its own radius, the ``centre`` footprint,
the default passes, and no ``--spp`` given (:func:`groundtruth.render.settings`). The
box-filtered (``area``) references of the budget and everything else keep the defaults.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

PLAN_FILE = Path(__file__).with_name("spp_plan.toml")
PLAN_VERSION = 1
#: The footprint the plan is measured for: the comparisons' (reports.compare.FOOTPRINT).
PLAN_FOOTPRINT = "centre"
#: At most this many halvings of the default: a reference image a person reads stays clean.
MAX_HALVINGS = 3
#: And never fewer samples per pixel in one pass than this. Pixel-centre rays that graze a
#: shared triangle edge hit one side or the other by the wavefront's layout: cornell's direct
#: reference at 4 samples per pass (32 spp) differed from 256 spp's at 5 edge pixels, by up to
#: 0.48, where every pass agreed with the others (a zero variance: no noise floor sees it);
#: at 8, 16 and 64 per pass (64, 128, 512 spp) every pixel was within 1e-3 of it. That was
#: before the centre rays spread over groundtruth.footprint.CENTRE_SQUARE, which gives such
#: pixels a variance: since, at 4 per pass, cornell's, corner-bleed's and far-wall's direct
#: references differ from 256 spp's by up to 0.038, 0.031 and 0.014, each pixel within 5 of
#: its standard deviations (or 1e-3). The minimum is kept: lowering it would cut only direct
#: references of a second or less, and the plan and bounds would be proposed again.
MIN_SPP_PER_PASS = 8

#: How a reference's noise (the standard deviation of its mean) grows when its samples are cut
#: from ``now`` to ``fewer``: by (now / fewer) ** NOISE_GROWTH[sampler]; each metric's floor
#: then grows by that to its power (:data:`metrics.FLOOR_NOISE_POWER`: RMSE's as the noise,
#: relMSE's as its square). Independent samples: 0.5 exactly (variance ~ 1/N). Stratified
#: samples converge faster where the integrand is smooth, so a cut costs them more: with the
#: library's multijitter sampler the variance of indirect1 references grew by 2.1-3.2x per
#: halving from 2048 to 128 spp (mirror-floor, cornell, glossy-ramp, env-sky:
#: ``python -m reports.sampler_gain``), so 1.0 (noise x2, variance x4 per halving) is taken. A
#: sampler without a measured entry is a KeyError, not another's figure. Giving samples back,
#: the noise is taken to shrink as independent samples' does (0.5), less than any measured one.
NOISE_GROWTH = {"independent": 0.5, "multijitter": 1.0}
NOISE_SHRINK = 0.5


def noise_scale(sampler: str, now: int, target: int) -> float:
    """What the noise of a reference measured at ``now`` spp is multiplied by at ``target`` spp
    (both counts as rendered), taken on the side that overstates it."""
    exponent = NOISE_GROWTH[sampler] if target < now else NOISE_SHRINK
    return (now / target) ** exponent


#: What a record says of its reference's samples (``reference.spp_from``).
FROM_GIVEN, FROM_PLAN, FROM_DEFAULT = "asked for", "the library's sample plan", "the component's default"


@dataclass(frozen=True)
class Entry:
    scene: str
    component: str
    spp: int
    reason: str


class PlanError(ValueError):
    """The plan file breaks its own rules (a shipped file: an internal error, not bad input)."""


def allowed_spp(component: str) -> tuple[int, ...]:
    """The counts an entry may take: the default halved 1..MAX_HALVINGS times, each pass of
    the default pass count keeping MIN_SPP_PER_PASS samples."""
    from .samples import DEFAULT_PASSES, DEFAULT_SPP

    base = DEFAULT_SPP[component]
    return tuple(base >> k for k in range(1, MAX_HALVINGS + 1)
                 if base >> k >= MIN_SPP_PER_PASS * DEFAULT_PASSES)


def parse(text: str, where: str = "the sample plan") -> dict[tuple[str, str], Entry]:
    from scenes.registry import SCENES

    from .layers import COMPONENTS

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise PlanError(f"{where}: not valid TOML ({exc})") from None
    if data.get("version") != PLAN_VERSION or isinstance(data.get("version"), bool):
        raise PlanError(f"{where}: version must be {PLAN_VERSION}; got {data.get('version')!r}")
    if set(data) - {"version", "reference"}:
        raise PlanError(f"{where}: the file holds version and [[reference]] entries only; got "
                        f"{', '.join(sorted(set(data) - {'version', 'reference'}))}")
    entries = data.get("reference", [])
    if not isinstance(entries, list):
        raise PlanError(f"{where}: reference must be an array of tables ([[reference]]); "
                        f"got {type(entries).__name__}")
    names = {s.name for s in SCENES}
    out: dict[tuple[str, str], Entry] = {}
    for i, e in enumerate(entries):
        at = f"{where}, entry {i + 1}"
        if not isinstance(e, dict) or set(e) != {"scene", "component", "spp", "reason"}:
            got = ", ".join(sorted(e)) if isinstance(e, dict) else repr(e)
            raise PlanError(f"{at}: an entry has exactly scene, component, spp and reason; "
                            f"got {got}")
        if not isinstance(e["scene"], str) or e["scene"] not in names:
            raise PlanError(f"{at}: scene must be a built-in scene; got {e['scene']!r}")
        if not isinstance(e["component"], str) or e["component"] not in COMPONENTS:
            raise PlanError(f"{at}: component must be one of {', '.join(COMPONENTS)}; "
                            f"got {e['component']!r}")
        allowed = allowed_spp(e["component"])
        if type(e["spp"]) is not int or e["spp"] not in allowed:
            raise PlanError(f"{at}: spp must be the default halved 1 to {MAX_HALVINGS} times, "
                            f"{MIN_SPP_PER_PASS} or more per pass "
                            f"({', '.join(map(str, allowed)) or 'none'}); got {e['spp']!r}")
        if not isinstance(e["reason"], str) or not e["reason"].strip():
            raise PlanError(f"{at}: every entry states its reason; got {e['reason']!r}")
        key = (e["scene"], e["component"])
        if key in out:
            raise PlanError(f"{at}: {key[0]} {key[1]} is listed twice")
        out[key] = Entry(e["scene"], e["component"], e["spp"], e["reason"])
    return out


@lru_cache(maxsize=1)
def shipped() -> dict[tuple[str, str], Entry]:
    return parse(PLAN_FILE.read_text(), str(PLAN_FILE))


def planned(loaded, component: str, footprint: str) -> Entry | None:
    """The plan's entry for a built-in scene at its defaults and library film, or None (the
    caller, :func:`groundtruth.render.settings`, checks the radius and passes)."""
    info = loaded.source.info
    if info is None or footprint != PLAN_FOOTPRINT or loaded.parameters \
            or tuple(loaded.resolution) != tuple(info.resolution):
        return None
    return shipped().get((info.name, component))
