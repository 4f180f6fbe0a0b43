"""Renders a report's comparisons share: two methods whose renders are the same computation.

``ssdo`` and ``ssdo-do`` run the same pass with the same settings and read different outputs of
it; a report compared each by rendering it again, with the same repeats. :func:`render` gives
the second the first's result (outputs and timings: the same measurement of the same work),
and says whose it was. The key is everything the render depends on: the scene object itself,
the passes and composite of the methods it runs, their resolved settings, the repeats, the
warm-up and ``lighting``. Kept: the last KEEP renders while their images stay under
KEEP_BYTES together (a report at 1024x1024 holds fewer), read-only.
"""
from __future__ import annotations

KEEP = 8
KEEP_BYTES = 256 * 2**20
_kept: list = []  # (scene data, key, method, RenderResult), the newest last


def _bytes(result) -> int:
    return sum(image.nbytes for image in result.outputs.values())


def _key(scene, method: str, settings, repeats: int, warmup: int, lighting: bool):
    from renderer import pipeline

    methods = pipeline.methods_of(scene, method)
    # the pass declarations themselves: ssr-linear's and ssr-hiz's passes share a name but
    # not their build (the tracer)
    work = tuple((tuple(m.passes), m.composite, m.lit) for m in methods)
    resolved = pipeline.resolve_settings(scene, method, settings)
    return (work, repr(sorted((k, sorted(v.items())) for k, v in resolved.items())),
            int(repeats), int(warmup), bool(lighting))


def render(scene, method: str, settings=None, *, repeats: int, warmup: int,
           lighting: bool = True):
    """(RenderResult, the method whose render it is): :func:`renderer.pipeline.render`, or the
    kept result of a render that did the same work."""
    from renderer import pipeline

    key = _key(scene, method, settings, repeats, warmup, lighting)
    for entry in _kept:
        if entry[0] is scene and entry[1] == key:
            return entry[3], entry[2]
    result = pipeline.render(scene, method, settings, repeats=repeats, warmup=warmup,
                             lighting=lighting)
    for image in result.outputs.values():
        image.flags.writeable = False  # a later comparison reads the same arrays
    _kept.append((scene, key, result.method, result))
    del _kept[:-KEEP]
    while len(_kept) > 1 and sum(_bytes(e[3]) for e in _kept) > KEEP_BYTES:
        del _kept[0]
    return result, result.method


def forget() -> None:
    """Drop the kept renders (a test's fresh start; ``ssgi compare --watch`` never shares
    renders, so an edited shader always renders anew)."""
    _kept.clear()
