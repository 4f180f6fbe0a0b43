"""What each screen-space method is compared with, and which methods a scene calls for.

``reference`` is the ground-truth layer the method approximates; ``visible`` is the part of it
that any single-layer screen-space method could have gathered (error against it is the
algorithm's own); ``blame`` is the layer prefix whose visible/offscreen/hidden and near/far
parts explain the rest.
"""
from __future__ import annotations

from dataclasses import dataclass

from scenes.errors import InputError
from scenes.registry import METHODS


@dataclass(frozen=True)
class MethodSpec:
    name: str
    output: str  # renderer output compared
    component: str  # ground-truth component rendered
    reference: str  # its layer compared with
    visible: str | None = None
    blame: str | None = None
    uses_radius: bool = False
    off_value: float = 0.0  # the output with the effect switched off (a null output)


METHOD_SPECS = {
    "direct": MethodSpec("direct", "direct", "direct", "direct"),
    "ssao": MethodSpec("ssao", "ao", "ao", "ao", uses_radius=True, off_value=1.0),
    "ssdo": MethodSpec("ssdo", "indirect_diffuse", "indirect1", "indirect1.diffuse",
                       visible="indirect1.diffuse.visible.near", blame="indirect1.diffuse",
                       uses_radius=True),
    "ssr-linear": MethodSpec("ssr-linear", "specular_indirect", "indirect1", "indirect1.glossy",
                             visible="indirect1.glossy.visible", blame="indirect1.glossy"),
    "ssr-hiz": MethodSpec("ssr-hiz", "specular_indirect", "indirect1", "indirect1.glossy",
                          visible="indirect1.glossy.visible", blame="indirect1.glossy"),
}
assert set(METHOD_SPECS) == set(METHODS)


def spec(method: str) -> MethodSpec:
    if method not in METHOD_SPECS:
        raise InputError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    return METHOD_SPECS[method]


def applicable(loaded) -> tuple[str, ...]:
    """The scene's declared methods, or for a user's XML what its materials call for."""
    info = loaded.source.info
    if info is not None:
        return info.methods
    data = loaded.data
    out = ["direct"]
    if any(m.has_diffuse for m in data.materials):
        out += ["ssao", "ssdo"]
    if data.has_glossy:
        out += ["ssr-linear", "ssr-hiz"]
    return tuple(out)


def default_radius(loaded, fallback: float = 0.5) -> float:
    info = loaded.source.info
    if info is not None and "radius" in info.method_params:
        return float(info.method_params["radius"])
    return fallback
