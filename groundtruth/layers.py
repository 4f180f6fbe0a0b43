"""Names of the components, their layers and the EXR channels that hold them.

``indirect1`` is rendered as twelve *elementary* parts, one per (lobe, blame, distance)::

    lobe     diffuse | glossy              (each BSDF lobe's own share at the first hit p)
    blame    visible | offscreen | hidden  (where the secondary vertex q is, seen from the camera)
    distance near | far                    (|p - q| against the method's radius)

Every other layer name is an aggregate: drop any of the three fields to sum over it, keeping the
order lobe, blame, distance: ``indirect1``, ``indirect1.glossy``, ``indirect1.visible.near``,
``indirect1.diffuse.far``, ... (36 names in all). Aggregates are summed per pass, before the
statistics, so each has its own correct variance (the parts of one sample are correlated).

Beside that partition, ``indirect1`` has a *screen-bound* layer: the same one-bounce light with
q's contribution replaced by what the screen holds for q under the default sender model (q's
diffuse direct light from the scene's lights, the environment included, towards the camera; no
glossy direct light, no emission), counted only where q is visible. It is rendered as four more
elementary parts ``indirect1.<lobe>.screen.<near|far>`` with the aggregates ``indirect1.screen``,
``indirect1.screen.near``, ``indirect1.<lobe>.screen`` ... (9 names). The error budget
(:mod:`reports.budget`) compares a method with it: that difference is the algorithm's own error.

EXR channels (tev and OpenImageIO group them by the dotted prefix): the mean of layer ``L`` is
``L.R``, ``L.G``, ``L.B``; the variance of that mean is ``variance.L.R`` etc.
"""
from __future__ import annotations

import itertools

from scenes.errors import InputError

COMPONENTS = ("full", "direct", "ao", "indirect1", "env")
#: The ``env`` component (groundtruth/integrators.py, ``ssgi_env``): the environment light the
#: diffuse lobes reflect at p, by what lies along each direction. ``env.diffuse``: what arrives
#: (the truth); ``.near``: what a visibility test within the radius lets through (blocked
#: beyond r counts as open); ``.offscreen.near`` / ``.hidden.near``: *minus* the light occluders
#: within r block when the camera cannot see them (off-screen, hidden), so that subtracting
#: them, as the budget's chain does, adds that light back; ``.visible.near``: what a screen
#: that sees only the visible occluders within r lets through (near - offscreen - hidden);
#: ``.unshadowed``: no visibility at all (image-based light).
ENV_LAYERS = ("env.diffuse", "env.diffuse.near", "env.diffuse.offscreen.near",
              "env.diffuse.hidden.near", "env.diffuse.visible.near", "env.diffuse.unshadowed")
LOBES = ("diffuse", "glossy")
BLAMES = ("visible", "offscreen", "hidden")
DISTANCES = ("near", "far")
CHANNELS = ("R", "G", "B")
VARIANCE_PREFIX = "variance."

#: (lobe, blame, distance) of each elementary part, in the integrator's AOV order.
ELEMENTARY = tuple(itertools.product(LOBES, BLAMES, DISTANCES))
SCREEN = "screen"
#: (lobe, distance) of each elementary screen-bound part; their AOVs follow ELEMENTARY's.
SCREEN_ELEMENTARY = tuple(itertools.product(LOBES, DISTANCES))


def _name(fields) -> str:
    return ".".join(("indirect1",) + tuple(f for f in fields if f is not None))


def indirect1_names() -> tuple[str, ...]:
    """The 36 layer names of the partition of ``indirect1`` (the total first, the elementary
    parts last), then the 9 screen-bound ones."""
    combos = itertools.product((None,) + LOBES, (None,) + BLAMES, (None,) + DISTANCES)
    names = [_name(c) for c in combos]
    screen = [_name((lobe, SCREEN, d)) for lobe in (None,) + LOBES for d in (None,) + DISTANCES]
    return tuple(sorted(names, key=lambda n: (n.count("."), names.index(n)))) + tuple(screen)


def screen_members(name: str) -> tuple[int, ...] | None:
    """Indices into :data:`SCREEN_ELEMENTARY` of the parts whose sum is screen-bound layer
    ``name``; None when ``name`` is a layer of the partition."""
    fields = name.split(".")[1:]
    if SCREEN not in fields:
        return None
    lobe = fields[0] if fields[0] in LOBES else None
    rest = fields[fields.index(SCREEN) + 1:]
    if fields[:fields.index(SCREEN)] not in ([], [lobe]) or rest not in ([], ["near"], ["far"]):
        raise InputError(f"layer {name!r}: a screen-bound layer is "
                         "indirect1[.<lobe>].screen[.<near|far>]")
    return tuple(i for i, (lb, d) in enumerate(SCREEN_ELEMENTARY)
                 if lobe in (None, lb) and (not rest or rest[0] == d))


def members(name: str) -> tuple[int, ...]:
    """Indices into :data:`ELEMENTARY` of the parts whose sum is layer ``name``."""
    fields = name.split(".")[1:]
    if not name.startswith("indirect1") or name.split(".")[0] != "indirect1":
        raise InputError(f"not an indirect1 layer: {name!r}")
    picked = {}
    for f in fields:
        for axis, values in enumerate((LOBES, BLAMES, DISTANCES)):
            if f in values:
                if axis in picked or any(a > axis for a in picked):
                    raise InputError(f"layer {name!r}: fields go lobe.blame.distance, once each")
                picked[axis] = f
                break
        else:
            raise InputError(f"layer {name!r}: unknown field {f!r} (lobes {LOBES}, "
                             f"blames {BLAMES}, distances {DISTANCES})")
    return tuple(i for i, part in enumerate(ELEMENTARY)
                 if all(part[axis] == value for axis, value in picked.items()))


def layer_names(component: str) -> tuple[str, ...]:
    """The layers a reference of ``component`` stores."""
    check_component(component)
    if component == "indirect1":
        return indirect1_names()
    return ENV_LAYERS if component == "env" else (component,)


def check_component(component: str) -> str:
    if component not in COMPONENTS:
        raise InputError(f"unknown component {component!r}; choose one of {', '.join(COMPONENTS)}")
    return component


def mean_channels(layer: str) -> list[str]:
    return [f"{layer}.{c}" for c in CHANNELS]


def variance_channels(layer: str) -> list[str]:
    return [f"{VARIANCE_PREFIX}{layer}.{c}" for c in CHANNELS]


def depends_on_radius(layer: str) -> bool:
    """Whether a layer's quantity changes with the method's radius: AO (occlusion within it) and
    the layers split by distance (``near``, ``far``); not the others, which sum over distance
    (``indirect1.diffuse``, ``env.diffuse``, the direct light)."""
    fields = layer.split(".")
    return fields[0] == "ao" or any(f in DISTANCES for f in fields)
