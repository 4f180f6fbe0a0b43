"""The file formats the generated scenes are committed in, written and read back.

Every artefact is built in memory first (:class:`Artefact`), so the tests can compare what the
code makes with what is committed without writing anything. Images are compared by their
pixels, not their bytes: EXR compression is the zlib on the machine, whose output may differ
from one build to another while the pixels cannot.

Textures are linear half-float EXRs, not 8-bit PNGs: Mitsuba keeps a PNG's 8-bit values (its
traversed data is uint8) and converts them in its own lookup, a second colour path for the
rasterizer to match, while a float texture means the same number on both sides.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import atomic


@dataclass(frozen=True)
class Artefact:
    """One committed file: ``kind`` is 'text' (XML), 'ply' (bytes) or 'exr' (float pixels
    (H, W, C), stored as half floats)."""

    path: str  # relative to scenes/builtin
    kind: str
    content: object

    def write(self, root: Path) -> Path:
        final = root / self.path
        final.parent.mkdir(parents=True, exist_ok=True)
        if self.kind == "text":
            return atomic.write_text(final, self.content)
        if self.kind == "ply":
            return atomic.write_bytes(final, self.content)
        if self.kind == "exr":
            return write_image(final, self.content)
        raise ValueError(f"unknown artefact kind {self.kind!r}")


def write_image(path: Path, pixels: np.ndarray) -> Path:
    """Float pixels as a half-float ZIP EXR (half: colours and roughness need no more than 3
    significant digits, the sky's sun fits its range, and it halves the committed size)."""
    import OpenImageIO as oiio

    pixels = as_half(pixels)
    spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], pixels.shape[2], "half")
    spec.attribute("compression", "zip")
    # OpenImageIO stamps the time of writing otherwise: every regeneration would change the
    # committed bytes while no pixel changed.
    spec.attribute("DateTime", "")
    return atomic.write_image(path, spec, pixels)


def as_half(pixels: np.ndarray) -> np.ndarray:
    """What an EXR artefact holds once stored: float32 values of its half floats, (H, W, C)."""
    p = np.asarray(pixels, np.float32)
    return (p[..., None] if p.ndim == 2 else p).astype(np.float16).astype(np.float32)


def ply_bytes(positions: np.ndarray, normals: np.ndarray, faces: np.ndarray) -> bytes:
    """A binary little-endian PLY of a triangle mesh with vertex normals (Mitsuba's reader)."""
    n, f = positions.shape[0], faces.shape[0]
    header = ("ply\nformat binary_little_endian 1.0\n"
              f"element vertex {n}\n"
              "property float x\nproperty float y\nproperty float z\n"
              "property float nx\nproperty float ny\nproperty float nz\n"
              f"element face {f}\nproperty list uchar int vertex_indices\nend_header\n")
    vertex = np.concatenate([positions, normals], axis=1).astype("<f4")
    face = np.zeros(f, dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"], face["i"] = 3, faces
    return header.encode("ascii") + vertex.tobytes() + face.tobytes()


def read_ply(data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """(vertex floats (N, 6), faces (F, 3)) of a file :func:`ply_bytes` wrote."""
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode("ascii").split("\n")
    n = int(next(h for h in header if h.startswith("element vertex")).split()[-1])
    f = int(next(h for h in header if h.startswith("element face")).split()[-1])
    vertex = np.frombuffer(data, "<f4", n * 6, end).reshape(n, 6)
    face = np.frombuffer(data, [("n", "u1"), ("i", "<i4", (3,))], f, end + n * 24)
    if not (face["n"] == 3).all():
        raise ValueError("only triangles are written")
    return vertex, face["i"].astype(np.int64)


__all__ = ["Artefact", "write_image", "as_half", "ply_bytes", "read_ply"]
