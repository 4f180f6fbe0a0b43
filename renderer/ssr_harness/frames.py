"""G-buffer frames of a scene for SSR tests and benchmarks.

``scene_frame`` rasterises the scene with the pipeline's G-buffer pass. ``lighting="albedo"``
fills ``direct_diffuse`` with the diffuse albedo (geometry-only checks and timing, which do not
depend on the light); ``lighting="direct"`` runs the pipeline's direct pass.
"""
from __future__ import annotations

import numpy as np

from ..context import get_context


def scene_frame(scene, width: int, height: int, *, lighting: str = "albedo", parameters=None):
    """(Renderer, Frame) for a built-in scene name / XML path or a ``SceneData``."""
    import scenes
    from ..gbuffer import GBufferPass
    from ..pipeline import Renderer

    data = scene if hasattr(scene, "meshes") else scenes.load_data(
        scene, resolution=(width, height), parameters=parameters)
    renderer = Renderer(data, width, height)
    frame = renderer.frame()
    if lighting == "direct":
        renderer.render("direct")
        return renderer, frame
    if lighting != "albedo":
        raise ValueError(f"lighting must be 'albedo' or 'direct'; got {lighting!r}")
    GBufferPass(get_context(), data, renderer.material_buffer).run(
        frame, renderer.camera, renderer._fbos["gbuffer"])
    albedo = np.frombuffer(frame.textures["albedo"].read(), np.float32).reshape(height, width, 4)
    stand_in = albedo.copy()
    stand_in[..., 3] = 1.0
    frame.textures["direct_diffuse"].write(stand_in.tobytes())
    renderer.frame_changed()
    return renderer, frame


def read(tex, width: int, height: int) -> np.ndarray:
    """(H, W, C) float32 of a texture, top row first."""
    data = np.frombuffer(tex.read(), np.float32).reshape(height, width, tex.components)
    return data[::-1].copy()
