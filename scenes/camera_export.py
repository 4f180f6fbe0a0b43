"""A scene's camera in the terms another engine needs to render the same view.

Pure numpy, no GL. Two conventions are written out:

``opengl``
    Exactly what the suite's rasterizer uploads (:meth:`scenes.model.Camera.view_matrix` and
    :meth:`~scenes.model.Camera.projection_matrix`, read by ``renderer/gbuffer``): right-handed
    view space looking down -z, clip z in [-1, 1], column vectors, ``p_clip = P @ V @ p_world``.
``direct3d``
    Left-handed view space looking down +z, clip z in [0, 1], row vectors,
    ``p_clip = p_world @ V @ P`` (the matrices as DirectXMath's ``XMMATRIX`` holds them, e.g.
    ``XMMatrixLookToLH`` / ``XMMatrixPerspectiveFovLH``).

Both give the same pixel for every world point: ``x = (ndc_x + 1) / 2 * width`` and
``y = (1 - ndc_y) / 2 * height`` with row 0 the image's top row and pixel (i, j) centred at
(i + 0.5, j + 0.5), as Mitsuba's film and :class:`renderer.frame.Frame` readback both are.
Matrices are written row-major as nested lists (``m[row][col]``) in both conventions.
"""
from __future__ import annotations

import math

import numpy as np

from .model import Camera

# GL view space (-z forward) to D3D view space (+z forward): x right and y up stay.
_GL_TO_D3D_VIEW = np.diag([1.0, 1.0, -1.0, 1.0])

CONVENTIONS = {
    "image": ("Row 0 is the top row of the image and column 0 its left column; pixel (i, j) "
              "(column i, row j) has its centre at (i + 0.5, j + 0.5) in pixel units, so the "
              "image spans [0, width] x [0, height]. A point lands at x = (ndc_x + 1) / 2 * width, "
              "y = (1 - ndc_y) / 2 * height in both conventions."),
    "opengl": ("Right-handed view space: camera at the origin looking down -z, +x right, +y up. "
               "Clip z in [-1, 1] (near -> -1, far -> +1). Column vectors: "
               "p_clip = projection @ view @ (x, y, z, 1); ndc = p_clip.xyz / p_clip.w. Matrices "
               "are written row-major (m[row][col]); transpose them (or pass transpose=GL_TRUE) "
               "for glUniformMatrix4fv's column-major layout. This is what the suite's own "
               "rasterizer uses."),
    "direct3d": ("Left-handed view space: camera at the origin looking down +z, +x right, +y up. "
                 "Clip z in [0, 1] (near -> 0, far -> 1). Row vectors: "
                 "p_clip = (x, y, z, 1) @ view @ projection; ndc = p_clip.xyz / p_clip.w. "
                 "Matrices are written row-major (m[row][col]) as DirectXMath's XMMATRIX holds "
                 "them (XMMatrixLookToLH, XMMatrixPerspectiveFovLH); HLSL mul(p, M) with "
                 "row_major matrices, or transpose for the default column_major packing."),
}


def y_fov(camera: Camera) -> float:
    """Vertical field of view in degrees (the camera stores the horizontal one)."""
    tan_x = math.tan(math.radians(camera.x_fov) / 2.0)
    return math.degrees(2.0 * math.atan(tan_x / camera.aspect))


def opengl_matrices(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """``(view, projection)`` for column vectors, GL clip space: the rasterizer's own."""
    return camera.view_matrix(), camera.projection_matrix()


def direct3d_matrices(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """``(view, projection)`` for row vectors, left-handed view space, clip z in [0, 1]."""
    view_col = _GL_TO_D3D_VIEW @ camera.view_matrix()
    tan_x = math.tan(math.radians(camera.x_fov) / 2.0)
    tan_y = tan_x / camera.aspect
    n, f = camera.near, camera.far
    proj_col = np.zeros((4, 4))
    proj_col[0, 0] = 1.0 / tan_x
    proj_col[1, 1] = 1.0 / tan_y
    proj_col[2, 2] = f / (f - n)
    proj_col[2, 3] = -f * n / (f - n)
    proj_col[3, 2] = 1.0
    return view_col.T, proj_col.T


def _basis(camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World-space (forward, up, right) unit vectors of the camera as the image shows it."""
    inv_view = np.linalg.inv(camera.view_matrix())  # GL view space to world
    right, up, back = (inv_view[:3, k] / np.linalg.norm(inv_view[:3, k]) for k in range(3))
    return -back, up, right


def _rows(m: np.ndarray) -> list[list[float]]:
    return [[float(v) for v in row] for row in np.asarray(m, dtype=np.float64)]


def _vec(v: np.ndarray) -> list[float]:
    return [float(x) + 0.0 for x in v]  # + 0.0: no "-0.0" in the JSON


def describe(camera: Camera) -> dict:
    """Everything a user's engine needs to render this camera's view, JSON-ready."""
    forward, up, right = _basis(camera)
    gl_view, gl_proj = opengl_matrices(camera)
    dx_view, dx_proj = direct3d_matrices(camera)
    return {
        "film": {"width": camera.width, "height": camera.height},
        "camera": {"position": _vec(camera.position), "forward": _vec(forward), "up": _vec(up),
                   "right": _vec(right), "y_fov_deg": y_fov(camera), "x_fov_deg": camera.x_fov,
                   "aspect": camera.aspect, "near": camera.near, "far": camera.far},
        "opengl": {"view": _rows(gl_view), "projection": _rows(gl_proj)},
        "direct3d": {"view": _rows(dx_view), "projection": _rows(dx_proj)},
        "conventions": dict(CONVENTIONS),
    }


__all__ = ["CONVENTIONS", "describe", "direct3d_matrices", "opengl_matrices", "y_fov"]
