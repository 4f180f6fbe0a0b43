"""Names of the components, their layers and the EXR channels that hold them.

``indirect1`` is rendered as twelve *elementary* parts, one per (lobe, blame, distance)::

    lobe     diffuse | glossy              (the BSDF lobe sampled at the first hit p)
    blame    visible | offscreen | hidden  (where the secondary vertex q is, seen from the camera)
    distance near | far                    (|p - q| against the method's radius)

Every other layer name is an aggregate: drop any of the three fields to sum over it, keeping the
order lobe, blame, distance: ``indirect1``, ``indirect1.glossy``, ``indirect1.visible.near``,
``indirect1.diffuse.far``, ... (36 names in all). Aggregates are summed per pass, before the
statistics, so each has its own correct variance (the parts of one sample are correlated).

EXR channels (tev and OpenImageIO group them by the dotted prefix): the mean of layer ``L`` is
``L.R``, ``L.G``, ``L.B``; the variance of that mean is ``variance.L.R`` etc.
"""
from __future__ import annotations

import itertools

from scenes.errors import InputError

COMPONENTS = ("full", "direct", "ao", "indirect1")
LOBES = ("diffuse", "glossy")
BLAMES = ("visible", "offscreen", "hidden")
DISTANCES = ("near", "far")
CHANNELS = ("R", "G", "B")
VARIANCE_PREFIX = "variance."

#: (lobe, blame, distance) of each elementary part, in the integrator's AOV order.
ELEMENTARY = tuple(itertools.product(LOBES, BLAMES, DISTANCES))


def _name(fields) -> str:
    return ".".join(("indirect1",) + tuple(f for f in fields if f is not None))


def indirect1_names() -> tuple[str, ...]:
    """All 36 layer names of ``indirect1``: the total first, the elementary parts last."""
    combos = itertools.product((None,) + LOBES, (None,) + BLAMES, (None,) + DISTANCES)
    names = [_name(c) for c in combos]
    return tuple(sorted(names, key=lambda n: (n.count("."), names.index(n))))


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
    return indirect1_names() if component == "indirect1" else (component,)


def check_component(component: str) -> str:
    if component not in COMPONENTS:
        raise InputError(f"unknown component {component!r}; choose one of {', '.join(COMPONENTS)}")
    return component


def mean_channels(layer: str) -> list[str]:
    return [f"{layer}.{c}" for c in CHANNELS]


def variance_channels(layer: str) -> list[str]:
    return [f"{VARIANCE_PREFIX}{layer}.{c}" for c in CHANNELS]
