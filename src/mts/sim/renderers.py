"""The renderer backends `renderer.backend` names (conf/renderer/*.yaml): how a world's bodies
reach pybullet, and which of its renderers draws them.

A backend is a class with no arguments that gives `connect(client)` (the pybullet renderer
flag, loading a plugin if it needs one), `visual_shape(client, body, files)` (the body's visual
shape id) and `after_image(client, ...)` (any call the renderer needs after each image). `files`
is a folder the world removes once its bodies are made: pybullet reads a file when the shape is
created, so nothing is left on the disk. A user's backend is a class in their own module, named
by its dotted path.
"""

from __future__ import annotations

import hashlib
import pkgutil
from pathlib import Path
from typing import Any

from mts.core.files import write_text
from mts.sim import meshes
from mts.sim.world import Body, pb


class TinyRenderer:
    """pybullet's TinyRenderer (CPU, headless, deterministic): meshes handed over in memory."""

    def connect(self, client: Any) -> int:
        return pb.ER_TINY_RENDERER

    def visual_shape(self, client: Any, body: Body, files: Path) -> int:
        vertices, indices = body.mesh
        arrays = dict(vertices=vertices.tolist(), indices=indices.tolist(),
                      normals=meshes.vertex_normals(vertices, indices).tolist())
        if body.uv is not None:
            arrays["uvs"] = body.uv.tolist()
        return client.createVisualShape(pb.GEOM_MESH, meshScale=[1.0, 1.0, 1.0],
                                        rgbaColor=[*body.color, 1.0], **arrays)

    def after_image(self, client: Any, view: list[float], projection: list[float], light: dict[str, Any]) -> None:
        """TinyRenderer flips an internal state of its world on every image it makes: the same pose
        rendered twice in a row differs now and then by one level in one pixel (measured: 2 of
        333 views of a trajectory). A 1x1 image right after each one flips it back, so an image is
        a function of the world and the pose alone (about 0.5 ms, where a 256 px image costs 5)."""
        client.getCameraImage(1, 1, viewMatrix=view, projectionMatrix=projection, renderer=pb.ER_TINY_RENDERER,
                              flags=pb.ER_NO_SEGMENTATION_MASK, **light)


class EglRenderer:
    """pybullet's EGL plugin (a GPU if present, else Mesa's software renderer). Its shape
    converter reads meshes from OBJ files only, so each mesh is written to the world's folder."""

    def connect(self, client: Any) -> int:
        egl = pkgutil.get_loader("eglRenderer")
        if egl is None:
            raise RuntimeError("renderer.backend: pybullet's eglRenderer plugin is not installed")
        # The OBJ loader caches meshes by file name for the process; each world's folder is new.
        client.setPhysicsEngineParameter(enableFileCaching=0)
        client.loadPlugin(egl.get_filename(), "_eglRendererPlugin")
        return pb.ER_BULLET_HARDWARE_OPENGL

    def visual_shape(self, client: Any, body: Body, files: Path) -> int:
        text = meshes.obj_text(*body.mesh, uv=body.uv)
        path = files / f"{hashlib.sha1(text.encode()).hexdigest()[:16]}.obj"
        write_text(text, path)
        return client.createVisualShape(pb.GEOM_MESH, fileName=str(path), meshScale=[1.0, 1.0, 1.0],
                                        rgbaColor=[*body.color, 1.0])

    def after_image(self, client: Any, view: list[float], projection: list[float], light: dict[str, Any]) -> None:
        pass
