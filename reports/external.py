"""An image rendered elsewhere (a user's engine), read as a method's output.

``ssgi compare SCENE --image FILE --as METHOD`` compares the file with METHOD's ground truth
exactly as METHOD's own output is compared. The file must have the scene's film size and:

* a layer named after METHOD's output (``ao.Y``, ``indirect_diffuse.R/G/B``...: what
  ``ssgi render`` writes), or else
* plain channels: ``R, G, B`` (an ``A`` is ignored) for a radiance output, ``Y`` (what
  OpenImageIO names a single-channel image's channel) or R = G = B for a scalar one,

in linear float values, never negative, row 0 the image's top row, in a file of one part.
Anything else is one line of bad input, before any reference is rendered. A lone channel of
another name (``R``, ``Z``, ``A``, another output's layer) is refused: it was scored as the
output, a depth or an alpha as AO, one channel copied to three.

A file ``ssgi render`` wrote says what made it (``ssgi:scene_hash``, ``ssgi:method``,
``ssgi:like``, ``ssgi:passes``, ``ssgi:settings``), and :func:`check_origin` holds the
comparison to it: an image of another scene (or other ``--scene-set`` values), of a render that
did not run the method's passes (GTAO's ``ao`` as SSAO's, the Hi-Z walk's reflections as the
linear march's), of a user method while it was like another built-in, or at another radius
than the reference's had been scored as given. A file without them
(another engine's) is taken as it is. The record's ``output_source.rendered_by`` keeps what it
said.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from scenes.errors import InputError

from .schema import finite_json


def _pick(names: list[str], output: str, scalar: bool) -> list[int] | None:
    layered = [f"{output}.Y"] if scalar else [f"{output}.{c}" for c in "RGB"]
    if all(c in names for c in layered):
        return [names.index(c) for c in layered]
    for plain in (["Y"], ["R", "G", "B"]) if scalar else (["R", "G", "B"],):
        if all(c in names for c in plain):
            return [names.index(c) for c in plain]
    return None


def read(path: Path, method, width: int, height: int) -> tuple[np.ndarray, dict]:
    """(H, W, C) float32 of ``method``'s output from ``path``, and what the record says of it."""
    import OpenImageIO as oiio

    path = Path(path)
    if not path.is_file():
        what = ("no such file" if not path.exists() else
                "a folder, not an image file" if path.is_dir() else "not a regular file")
        raise InputError(f"--image {path}: {what}")
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise InputError(f"--image {path}: OpenImageIO cannot read it: "
                         f"{' '.join(oiio.geterror().split())}")
    try:
        spec, kind = inp.spec(), inp.format_name()
        made = {k: spec.getattribute(f"ssgi:{k}") for k in ORIGIN_KEYS}
        pixels = inp.read_image(0, 0, 0, spec.nchannels, "float")
        parts = 1
        while inp.seek_subimage(parts, 0):
            parts += 1
    finally:
        inp.close()
    if parts > 1:  # only the first would be read, whichever part holds the output
        raise InputError(f"--image {path}: the file holds {parts} parts (subimages); give one "
                         f"image with the output's channels")
    stored = str(spec.format)
    if stored not in ("half", "float", "double"):
        # 8- and 16-bit files hold display-encoded values (an sRGB PNG), not radiance
        raise InputError(f"--image {path}: a method's output is linear float radiance (an "
                         f"OpenEXR, or another float format); this {kind} file stores {stored}")
    if pixels is None:
        raise InputError(f"--image {path}: the pixels cannot be read")
    window = (spec.x, spec.y, spec.full_x, spec.full_y, spec.full_width, spec.full_height)
    if window != (0, 0, 0, 0, spec.width, spec.height):
        # the pixels would be compared as if they began at the film's corner
        raise InputError(f"--image {path}: the data window must be the whole image, from (0, 0); "
                         f"got {spec.width}x{spec.height} at ({spec.x}, {spec.y}) in a display "
                         f"window of {spec.full_width}x{spec.full_height} at ({spec.full_x}, "
                         f"{spec.full_y})")
    if (spec.width, spec.height) != (width, height):
        raise InputError(f"--image {path}: the film is {width}x{height}; the image is "
                         f"{spec.width}x{spec.height} (render it at the scene's film size, "
                         f"`ssgi scenes SCENE --camera`)")
    scalar = method.output_channels() == 1
    names = list(spec.channelnames)
    index = _pick(names, method.output, scalar)
    want = f"{method.output}.Y or Y" if scalar else f"{method.output}.R/G/B or R, G, B"
    if index is None:
        raise InputError(f"--image {path}: {method.name}'s output {method.output!r} needs "
                         f"channels {want}; the image has {', '.join(names)}")
    image = np.asarray(pixels, np.float32).reshape(height, width, spec.nchannels)[..., index]
    # Finiteness first: NaN equals nothing, so a NaN pixel would read as channels that differ.
    bad = int((~np.isfinite(image)).any(axis=-1).sum())
    if bad:
        raise InputError(f"--image {path}: {bad} pixels are NaN or Inf; every output must be "
                         f"finite")
    negative = int((image < 0).any(axis=-1).sum())
    if negative:  # here, before any reference is rendered (HDR-FLIP refused it after)
        raise InputError(f"--image {path}: {negative} pixels are negative (min "
                         f"{float(image.min()):.6g}); a method's output is non-negative linear "
                         f"radiance")
    if scalar and image.shape[-1] == 3:
        if not np.array_equal(image[..., 0], image[..., 1]) or not np.array_equal(
                image[..., 0], image[..., 2]):
            raise InputError(f"--image {path}: {method.name}'s output is one channel; the "
                             f"image's R, G and B differ (give a Y channel)")
        image = image[..., :1]
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    source = {"kind": "image", "path": str(path), "channels": [names[i] for i in index],
              "sha256": digest}
    made = {k: v for k, v in made.items() if v is not None}
    if made:
        source["rendered_by"] = _origin(path, made)
    return np.ascontiguousarray(image), source


#: What ``ssgi render`` records in its EXR (``ssgi:<key>``) and :func:`check_origin` reads.
#: ``like``: a user method's built-in twin (whose reference and bounds it is compared by).
ORIGIN_KEYS = ("scene", "scene_hash", "method", "like", "passes", "settings")
#: At most this many characters of a value read from the file go into an error line.
SHOWN_CHARS = 60


def _clipped(text: str) -> str:
    return text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS] + "..."


def _shown(value) -> str:
    return _clipped(repr(value))


def _is_setting(value) -> bool:
    return isinstance(value, (str, bool, int, float))  # finite: schema.finite_json read it


def _origin(path: Path, made: dict) -> dict:
    out = {k: str(v) for k, v in made.items()}
    if "passes" in out:
        out["passes"] = out["passes"].split()
    if "settings" in out:
        try:
            settings = finite_json(out["settings"])  # NaN, Infinity, 1e999: no record holds them
        except (ValueError, RecursionError):  # RecursionError: nested deeper than Python's stack
            settings = None
        if not isinstance(settings, dict) or not all(
                isinstance(v, dict) and all(_is_setting(x) for x in v.values())
                for v in settings.values()):
            raise InputError(f"--image {path}: its ssgi:settings must be a JSON table of each "
                             f"pass's settings, each a number, string or boolean (what `ssgi "
                             f"render` writes); got {_shown(out['settings'])}")
        out["settings"] = settings
    return out


def _check_method(path: Path, made: dict, loaded, method) -> None:
    """The file's layer was written by a pass ``method`` runs: its render ran every pass
    declaration of ``method`` (``ssdo``'s file holds ``ssdo-do``'s output, the same pass's;
    ssr-linear's and ssr-hiz's passes share a name, not a declaration); a user method's file, by
    the method while it was like the same built-in (whose reference and bounds judge it)."""
    from renderer import registry

    made_by = made["method"]
    by = _clipped(made_by)
    if made_by == method.name and "like" in made and made["like"] != method.like:
        now = f"like {method.like}" if method.like else "built in"
        raise InputError(
            f"--image {path}: user method {method.name} was like {_clipped(made['like'])} when "
            f"`ssgi render` made it and is {now} now, which another reference and other bounds "
            f"judge: render it again")
    if made_by == registry.ALL:
        ran = registry.methods_of(registry.ALL, loaded.data)
    else:
        known = registry.loaded(made_by)
        ran = None if known is None else [known]
    if ran is None:  # a user method this process has not loaded: by its name alone
        if made_by == method.name:
            return
        missing = [d.name for d in method.passes]
    else:
        decls = {id(d) for m in ran for d in m.passes}
        missing = [d.name for d in method.passes if id(d) not in decls]
        if not missing:
            return
    if made_by == registry.ALL:
        raise InputError(
            f"--image {path}: `ssgi render --method all` made it with "
            f"{', '.join(m.name for m in ran) or 'no method'}, not {method.name}'s "
            f"{' '.join(missing)} pass: its {method.output} layer is another method's; render "
            f"it with --method {method.name}")
    give = made_by if registry.loaded(made_by) is not None else \
        f"the folder of user method {by}"
    raise InputError(
        f"--image {path}: it is `ssgi render`'s output of {by}, which does not run "
        f"{method.name}'s {' '.join(missing)} pass; --as {method.name} would score it as "
        f"{method.name}'s, by {method.name}'s bounds: give --as {give}")


def check_origin(path: Path, source: dict, loaded, method, radius: float,
                 radius_from: str) -> None:
    """The image is what ``ssgi render`` made of this scene with this method at this radius,
    where the file says what made it (:func:`read`'s ``rendered_by``); see the module's doc."""
    from renderer import pipeline

    made = source.get("rendered_by") or {}
    scene_hash = made.get("scene_hash")
    if scene_hash is not None and scene_hash != loaded.content_hash:
        raise InputError(
            f"--image {path}: `ssgi render` made it from scene "
            f"{_clipped(made.get('scene', '?'))} (hash "
            f"{scene_hash[:12]}); this comparison's {loaded.name} hashes "
            f"{loaded.content_hash[:12]} (another scene file, or --scene-set values other than "
            "the file's, as written: 1 and 1.0 differ, and so do a default and naming it): "
            "render the image from this scene")
    if made.get("method") is not None:
        _check_method(path, made, loaded, method)
    settings = made.get("settings") or {}
    for name in sorted(pipeline.radius_passes(loaded.data, method.name)):
        got = (settings.get(name) or {}).get("radius")
        if got is None:
            continue
        # got != radius, not float(got): Python compares an int of any size with a float exactly
        if not isinstance(got, (int, float)) or isinstance(got, bool) or got != radius:
            raise InputError(
                f"--image {path}: it was rendered at radius {_shown(got)} ({name}.radius in its "
                f"ssgi:settings); the reference would be at {radius:g} ({radius_from}): pass "
                f"--set radius={_shown(got)} to compare it at its own")
