"""Loaded Mitsuba BSDF -> :class:`Material`: the core plugin, its wrappers, their parameters.

Core plugins: ``diffuse``, ``conductor``, ``roughconductor``, ``plastic``, ``roughplastic``
(GGX), ``principled`` (isotropic, no clearcoat, sheen, flatness or transmission: a non-zero
value of one of those is refused by name) and ``blendbsdf`` of two core plugins with constant
parameters (its weight a constant or a bitmap). Wrappers, in any order, each at most once
(``twosided`` may repeat, it is idempotent): ``twosided``, ``normalmap`` or ``bumpmap`` (not
both), ``mask``. ``dielectric``, ``thindielectric`` and ``roughdielectric`` are refused with
the scene-parameter substitution README "Materials" describes. A fractional ``mask`` opacity
is translated with one warning: the G-buffer alpha-tests it.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from .errors import SceneError
from .model import Material, Texture
from .params import Params, description_field

# Mitsuba class name -> plugin name, for the plugins the renderer implements.
BSDF_PLUGINS = {
    "SmoothDiffuse": "diffuse",
    "SmoothConductor": "conductor",
    "RoughConductor": "roughconductor",
    "SmoothPlastic": "plastic",
    "RoughPlastic": "roughplastic",
    "Principled": "principled",
    "BlendBSDF": "blendbsdf",
}
WRAPPER_BSDFS = {"TwoSidedBRDF": "twosided", "NormalMap": "normalmap", "BumpMap": "bumpmap",
                 "MaskBSDF": "mask"}
#: Wrappers around one core BSDF: at most this many (mask, twosided, normalmap or bumpmap).
MAX_WRAPPERS = 3
#: Refractive plugins: refused, with the substitution README "Materials" documents.
REFRACTIVE_BSDFS = {"SmoothDielectric": "dielectric", "ThinDielectric": "thindielectric",
                    "RoughDielectric": "roughdielectric"}
# The parameters each plugin's traverse() exposes, and whether a texture is allowed there.
BSDF_PARAMS = {
    "diffuse": {"reflectance": "texture"},
    "conductor": {"eta": "rgb", "k": "rgb", "specular_reflectance": "rgb"},
    "roughconductor": {"alpha": "scalar-texture", "eta": "rgb", "k": "rgb",
                       "specular_reflectance": "rgb"},
    "plastic": {"diffuse_reflectance": "texture", "specular_reflectance": "rgb", "eta": "float"},
    "roughplastic": {"diffuse_reflectance": "texture", "specular_reflectance": "rgb",
                     "eta": "float", "alpha": "float"},
    "principled": {"base_color": "texture", "roughness": "scalar-texture",
                   "metallic": "scalar-texture", "spec_tint": "float"},
}
BSDF_DEFAULTS = {"specular_reflectance": (1.0, 1.0, 1.0)}
#: principled's lobes the rasterizer does not implement: each must be a constant 0.
PRINCIPLED_OFF = {
    "anisotropic": "anisotropic GGX needs a tangent frame per pixel",
    "spec_trans": "the rasterizer has no transmission",
    "clearcoat": "the clearcoat lobe is not implemented",
    "sheen": "the sheen lobe is not implemented",
    "flatness": "the fake subsurface lobe is not implemented",
}
#: principled's parameters that change only how Mitsuba samples, or lobes switched off above.
PRINCIPLED_IGNORED = ("main_specular_sampling_rate", "clearcoat_sampling_rate",
                      "diffuse_reflectance_sampling_rate", "sheen_tint.value",
                      "clearcoat_gloss.value")
SUBSTITUTION = ("substitute it in both renderers with a scene parameter: "
                '<default name="glass" value="{plugin}"/>, <bsdf type="$glass">, and '
                "--scene-set glass=plastic (README \"Materials\")")


class MaterialWarning(UserWarning):
    """A material the rasterizer draws differently from Mitsuba, in a way it states."""


def _nested(bsdf, i: int):
    import mitsuba as mi

    # Wrapper BSDFs hand their children to the traversal callback; collect them in order.
    children = []

    class _Collector(mi.TraversalCallback):
        def put(self, name, value, *_):
            if isinstance(value, mi.BSDF):
                children.append(value)

        def put_value(self, name, value, flags):
            pass

    bsdf.traverse(_Collector())
    if len(children) <= i:
        raise SceneError(f"wrapper BSDF '{bsdf.class_name()}' has no nested BSDF")
    return children[i]


def _refused(cls: str, source: Path, where: str) -> SceneError:
    if cls in REFRACTIVE_BSDFS:
        plugin = REFRACTIVE_BSDFS[cls]
        return SceneError(f"{source}: {where}: BSDF plugin '{cls}' ({plugin}) is not supported: "
                          "the rasterizer has no refraction; "
                          + SUBSTITUTION.format(plugin=plugin))
    return SceneError(f"{source}: {where}: BSDF plugin '{cls}' is not supported (supported: "
                      f"{', '.join(sorted(BSDF_PLUGINS.values()))}, "
                      f"{', '.join(sorted(set(WRAPPER_BSDFS.values())))})")


def _own(p: Params, nested_prefix: str) -> None:
    """A wrapper's parameters except its nested BSDF's (translated on their own)."""
    p.used.update(k for k in p.items if k.startswith(nested_prefix))
    p.check_consumed()


def material(bsdf, index: int, source: Path) -> Material:
    """The Material of a shape's BSDF (wrappers unwrapped, parameters checked)."""
    name = bsdf.id() or f"bsdf{index}"
    depth, probe = 0, bsdf
    while probe.class_name() in WRAPPER_BSDFS and depth <= MAX_WRAPPERS:
        depth += 1
        probe = _nested(probe, 0)
    if depth > MAX_WRAPPERS:
        raise SceneError(f"{source}: bsdf '{name}': wrapper BSDFs nest at most {MAX_WRAPPERS} "
                         "deep (mask, twosided, normalmap or bumpmap, in any order) around a "
                         f"supported BSDF; found another '{WRAPPER_BSDFS[probe.class_name()]}'"
                         " below them")
    wrap: dict = {"two_sided": False}
    seen: set[str] = set()
    while bsdf.class_name() in WRAPPER_BSDFS:
        kind = WRAPPER_BSDFS[bsdf.class_name()]
        if kind != "twosided" and kind in seen:
            raise SceneError(f"{source}: bsdf '{name}': '{kind}' wraps this BSDF twice; "
                             "each wrapper may appear at most once")
        seen.add(kind)
        if {"normalmap", "bumpmap"} <= seen:
            raise SceneError(f"{source}: bsdf '{name}': a normalmap and a bumpmap on one BSDF "
                             "are not supported; use one of them")
        p = Params(bsdf, kind, source)
        if kind == "twosided":
            if any(k.startswith("brdf_1.") for k in p.items):
                raise p.error("brdf_1", "twosided with two different BSDFs is not supported")
            wrap["two_sided"] = True
            _own(p, "brdf_0.")
        elif kind == "normalmap":
            wrap["normal_map"] = p.value("normalmap", "texture")
            wrap["map_in_two_sided"] = "twosided" in seen
            _own(p, "nested_bsdf.")
        elif kind == "bumpmap":
            wrap["map_in_two_sided"] = "twosided" in seen
            height = p.value("nested_texture", "scalar-texture")
            wrap["bump_scale"] = float(np.ravel(p.array("scale"))[0])
            # A constant height has no gradient: Mitsuba's frame is then the unperturbed one.
            wrap["bump_map"] = height if isinstance(height, Texture) else None
            for k in p.items:  # a non-bitmap height texture is refused by value()
                if k.startswith("nested_texture."):
                    p.used.add(k)
            _own(p, "nested_bsdf.")
        else:
            wrap["opacity"] = _opacity(p, name, source)
            _own(p, "nested_bsdf.")
        bsdf = _nested(bsdf, 0)
    core = _core(bsdf, name, source)
    hiding = sorted(seen - {"twosided"}) + (["blendbsdf"] if core.kind == "blendbsdf" else [])
    if hiding and "principled" in [core.kind, *(c.kind for c in core.children or ())]:
        # groundtruth.integrators splits principled's lobes from its attributes, which Mitsuba's
        # twosided passes through and these wrappers do not.
        warnings.warn(f"{source}: bsdf '{name}': a principled inside {' and '.join(hiding)}: "
                      "the references cannot split its lobes there (Mitsuba's principled "
                      "ignores the lobe mask), so its specular counts as diffuse light in "
                      "their env.diffuse and indirect1 lobe layers", MaterialWarning,
                      stacklevel=2)
    return Material(name=name, kind=core.kind, params=core.params, children=core.children,
                    **wrap)


def _opacity(p: Params, name: str, source: Path):
    op = p.value("opacity", "scalar-texture")
    if isinstance(op, Texture):
        fractional = not op.is_binary()
        what = (f"an opacity texture with texels in [{float(op.data.min()):.3g}, "
                f"{float(op.data.max()):.3g}]")
    else:
        fractional = op not in (0.0, 1.0)
        what = f"opacity {op:.6g}"
    if fractional:
        warnings.warn(f"{source}: bsdf '{name}' (mask): {what} is fractional; the rasterizer "
                      "alpha-tests it (opaque where opacity >= 0.5, a hole below) where Mitsuba "
                      "blends the surface with what lies behind it", MaterialWarning,
                      stacklevel=2)
    return op


def _core(bsdf, name: str, source: Path, *, nested_in: str | None = None) -> Material:
    cls = bsdf.class_name()
    where = f"bsdf '{name}'" if nested_in is None else nested_in
    if cls in WRAPPER_BSDFS and nested_in is not None:
        raise SceneError(f"{source}: {where} is a '{WRAPPER_BSDFS[cls]}' wrapper: a blendbsdf's "
                         "nested BSDFs must be plain BSDFs (put wrappers around the blendbsdf)")
    if cls not in BSDF_PLUGINS:
        raise _refused(cls, source, where)
    kind = BSDF_PLUGINS[cls]
    p = Params(bsdf, kind, source)
    if kind == "blendbsdf":
        if nested_in is not None:
            raise SceneError(f"{source}: {where} is a blendbsdf: a blendbsdf inside a "
                             "blendbsdf is not supported")
        weight = p.value("weight", "scalar-texture")
        children = tuple(_core(_nested(bsdf, i), f"{name}.bsdf_{i}", source,
                               nested_in=f"bsdf '{name}': blendbsdf's nested BSDF 'bsdf_{i}'")
                         for i in (0, 1))
        _own(p, "bsdf_")
        return Material(name=name, kind=kind, params={"weight": weight}, children=children)
    if kind in ("roughconductor", "roughplastic"):
        dist = description_field(bsdf, "distribution")
        if dist != "ggx":
            raise p.error("distribution", f"only 'ggx' is supported; got {dist!r}")
    params: dict = {}
    if kind == "roughconductor" and "alpha_u.value" in p.items:
        au, av = p.value("alpha_u", "float"), p.value("alpha_v", "float")
        if au != av:
            raise p.error("alpha_u", f"anisotropic roughness is not supported; got alpha_u "
                                     f"{au:.6g} != alpha_v {av:.6g}")
        p.used.add("alpha_v.value")
        params["alpha"] = au
    if kind == "principled":
        params.update(_principled(p))
    for pname, pkind in BSDF_PARAMS[kind].items():
        if pname not in params:
            params[pname] = p.value(pname, pkind, BSDF_DEFAULTS.get(pname))
    if kind in ("plastic", "roughplastic"):
        params["nonlinear"] = description_field(bsdf, "nonlinear") in ("1", "true")
    p.check_consumed()
    if nested_in is not None:
        textured = [k for k, v in params.items() if isinstance(v, Texture)]
        if textured:
            raise p.error(textured[0], f"in {where}: a blendbsdf's nested BSDFs take constant "
                                       "parameters (the G-buffer holds one set of per-pixel "
                                       "values, the blend weight's); got a bitmap")
    return Material(name=name, kind=kind, params=params)


def _principled(p: Params) -> dict:
    for pname, reason in PRINCIPLED_OFF.items():
        v = p.value(pname, "float")
        if v != 0.0:
            raise p.error(pname, f"must be 0 ({reason}); got {v:.6g}")
    p.used.update(k for k in PRINCIPLED_IGNORED if k in p.items)
    if "eta" in p.items:
        eta = p.value("eta", "float")
    else:
        # principled.cpp: eta = 2 / (1 - sqrt(0.08 specular)) - 1, in float32.
        s = np.float32(p.value("specular", "float"))
        if not 0.0 <= s <= 1.0:
            raise p.error("specular", f"must be in [0, 1]; got {float(s):.6g}")
        one = np.float32(1.0)
        eta = float(np.float32(2.0) * (one / (one - np.sqrt(np.float32(0.08) * s))) - one)
    return {"eta": eta}
