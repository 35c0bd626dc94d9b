"""Procedural triangle meshes for the scene: a lobed sweet pepper, its stem, a leaf blade.

Each function returns (vertices (N, 3), indices (M*3,)) in the object's own frame. They are
generated from config values at run time and handed to pybullet by the renderer backend
(mts.sim.renderers): in memory with per-vertex normals, or as Wavefront OBJ text (`obj_text`)
for pybullet's EGL plugin, which reads meshes from files only.
"""

from __future__ import annotations

import numpy as np


def _grid_indices(rows: int, cols: int, wrap_cols: bool) -> np.ndarray:
    """Two triangles per cell of a rows x cols vertex grid (row-major)."""
    tris = []
    last_col = cols if wrap_cols else cols - 1
    for i in range(rows - 1):
        for j in range(last_col):
            a = i * cols + j
            b = i * cols + (j + 1) % cols
            c = (i + 1) * cols + j
            d = (i + 1) * cols + (j + 1) % cols
            tris += [a, c, b, b, c, d]
    return np.asarray(tris, dtype=np.int32)


def double_sided(vertices: np.ndarray, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A back face for every triangle, on its own copy of the vertices so its normals face out."""
    back = indices.reshape(-1, 3)[:, ::-1] + len(vertices)
    return np.concatenate([vertices, vertices]), np.concatenate([indices, back.reshape(-1)]).astype(np.int32)


def vertex_normals(vertices: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Area-weighted average of the normals of the triangles around each vertex."""
    tris = indices.reshape(-1, 3)
    faces = np.cross(vertices[tris[:, 1]] - vertices[tris[:, 0]], vertices[tris[:, 2]] - vertices[tris[:, 0]])
    normals = np.zeros_like(vertices)
    for corner in range(3):
        np.add.at(normals, tris[:, corner], faces)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 1e-12, normals / np.maximum(length, 1e-12), [0.0, 0.0, 1.0])


def obj_text(vertices: np.ndarray, indices: np.ndarray, uv: np.ndarray | None = None) -> str:
    """The mesh as Wavefront OBJ text with normals, and texture coordinates if given (fixed
    formatting: same mesh, same bytes)."""
    normals = vertex_normals(vertices, indices)
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    if uv is not None:
        lines += [f"vt {u:.6f} {v:.6f}" for u, v in uv]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in normals]
    face = "{0}/{0}/{0}" if uv is not None else "{0}//{0}"
    lines += [" ".join(["f", *(face.format(i) for i in tri)]) for tri in indices.reshape(-1, 3) + 1]
    return "\n".join(lines) + "\n"


def panel(width: float, height: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A flat rectangle in the local x-y plane facing +z, centred at the origin, with its uv."""
    verts = np.array([[-0.5 * width, -0.5 * height, 0.0], [0.5 * width, -0.5 * height, 0.0],
                      [0.5 * width, 0.5 * height, 0.0], [-0.5 * width, 0.5 * height, 0.0]])
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    return verts, np.array([0, 1, 2, 0, 2, 3], dtype=np.int32), uv


def sweet_pepper(width: float, height: float, lobes: int, lobe_depth: float,
                 rings: int = 28, segments: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """A bell-pepper body centred at the origin, axis along +z (stem end up).

    Broad shoulders narrowing towards a blunt, lobed bottom; `lobes` ridges run top to bottom.
    """
    verts = []
    for i in range(rings + 1):
        theta = np.pi * i / rings  # 0 at the top pole, pi at the bottom
        taper = 1.0 - 0.18 * (theta / np.pi) ** 2  # wider shoulders than bottom
        flat_top = 1.0 - 0.22 * np.exp(-((theta / 0.45) ** 2))  # the dimple round the stem
        for j in range(segments):
            phi = 2.0 * np.pi * j / segments
            lobe = 1.0 + lobe_depth * np.cos(lobes * phi) * np.sin(theta) ** 0.5
            r = 0.5 * width * np.sin(theta) ** 0.85 * taper * lobe
            z = 0.5 * height * np.cos(theta) * flat_top
            verts.append([r * np.cos(phi), r * np.sin(phi), z])
    # Rows 0 and `rings` collapse to the poles; degenerate triangles there are harmless.
    return np.asarray(verts), _grid_indices(rings + 1, segments, wrap_cols=True)


def cylinder(radius: float, length: float, segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """A capped cylinder along +z from z=0 to z=length."""
    verts = []
    for z in (0.0, length):
        for j in range(segments):
            phi = 2.0 * np.pi * j / segments
            verts.append([radius * np.cos(phi), radius * np.sin(phi), z])
    verts += [[0.0, 0.0, 0.0], [0.0, 0.0, length]]
    bottom, top = 2 * segments, 2 * segments + 1
    caps = []
    for j in range(segments):
        k = (j + 1) % segments
        caps += [bottom, k, j, top, segments + j, segments + k]
    # Triangles wind counter-clockwise seen from outside, so the normals face out.
    side = _grid_indices(2, segments, wrap_cols=True).reshape(-1, 3)[:, ::-1].reshape(-1)
    return np.asarray(verts), np.concatenate([side, np.asarray(caps, dtype=np.int32)])


def leaf_blade(length: float, width: float, cup: float,
               stations: int = 30, across: int = 9) -> tuple[np.ndarray, np.ndarray]:
    """A lanceolate leaf blade centred at the origin in the local x-y plane, normal along +z.

    The outline is widest a little below the middle and pointed at the tip; the blade is cupped
    (edges raised by `cup`) and gently arched along its length, like a real pepper leaf.
    """
    verts = []
    for i in range(stations + 1):
        s = i / stations  # 0 at the base, 1 at the tip
        half_width = 0.5 * width * np.sin(np.pi * s ** 0.8) ** 0.9
        arch = 0.25 * cup * np.sin(np.pi * s)
        for j in range(across):
            t = -1.0 + 2.0 * j / (across - 1)
            verts.append([(s - 0.5) * length, t * half_width, cup * t * t - arch])
    return double_sided(np.asarray(verts), _grid_indices(stations + 1, across, wrap_cols=False))
