"""One pybullet world of a scene: its bodies, with the occluders or without them.

Every world owns its own `BulletClient` in DIRECT mode (never the global pybullet client), so
several worlds live side by side without sharing state. Meshes are generated from config values
and handed to pybullet as OBJ files named by their content (the EGL renderer cannot take
in-memory vertex arrays).
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import pkgutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mts.config.schema import CameraConfig, RendererConfig
from mts.core.files import write_bytes, write_text
from mts.geometry import Pose, matrix_to_quaternion_xyzw
from mts.sim import meshes


@contextlib.contextmanager
def _quiet_c_output(fd: int = 1):
    """Silence what C code writes straight to a file descriptor (1 or 2). C's own buffer is
    flushed while the descriptor still points at /dev/null: into a pipe or file it is not
    line-buffered."""
    (sys.stdout if fd == 1 else sys.stderr).flush()
    saved = os.dup(fd)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), fd)
        try:
            yield
        finally:
            ctypes.CDLL(None).fflush(None)
            os.dup2(saved, fd)
            os.close(saved)


with _quiet_c_output(2):  # pybullet prints its build time to stderr when first imported
    import pybullet as pb
    from pybullet_utils.bullet_client import BulletClient

# pybullet numbers its clients 0 .. 1023 (MAX_PHYSICS_CLIENTS in pybullet.c).
_MAX_CLIENTS = 1024


def live_clients() -> int:
    """pybullet clients connected in this process, as pybullet itself counts them."""
    return sum(pb.isConnected(physicsClientId=i) for i in range(_MAX_CLIENTS))


def _shared_folder() -> Path:
    folder = Path(tempfile.gettempdir()) / f"mts-meshes-{os.getuid()}"
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def mesh_file(vertices: np.ndarray, indices: np.ndarray, uv: np.ndarray | None = None) -> Path:
    """The mesh as an OBJ file named by its content, written once per machine."""
    text = meshes.obj_text(vertices, indices, uv)
    path = _shared_folder() / f"{hashlib.sha1(text.encode()).hexdigest()[:16]}.obj"
    if not path.exists():
        write_text(text, path)
    return path


TARGET, PLANT, OCCLUDER = "target", "plant", "occluder"


@dataclass(frozen=True)
class Body:
    """One rigid visual body of a scene.

    role: TARGET is the fruit the servo seeks (its pixels are the ground-truth mask; one per
    scene); OCCLUDER bodies are left out of the world that measures the unoccluded fruit; PLANT
    bodies are in every world. A texture (RGB uint8) is mapped through the mesh's per-vertex uv.
    """

    mesh: tuple[np.ndarray, np.ndarray]
    color: tuple[float, ...]
    position: np.ndarray
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    role: str = PLANT
    uv: np.ndarray | None = None
    texture: np.ndarray | None = None


def texture_file(image: np.ndarray) -> Path:
    """The RGB image as a PNG named by its content, written once per machine."""
    import cv2

    ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("could not encode a texture")
    data = png.tobytes()
    path = _shared_folder() / f"{hashlib.sha1(data).hexdigest()[:16]}.png"
    if not path.exists():
        write_bytes(data, path)
    return path


class World:
    """A pybullet world holding a scene's bodies, with its occluders or without them."""

    def __init__(self, camera: CameraConfig, renderer: RendererConfig, bodies: tuple[Body, ...],
                 light: dict[str, Any] | None, with_occluders: bool) -> None:
        self.camera = camera
        with _quiet_c_output(1):  # pybullet's C side prints "argv[0]=" on every connect
            self.client = BulletClient(connection_mode=pb.DIRECT)
        self._renderer = self._select_renderer(renderer.backend)
        self._light = dict(lightDirection=list(renderer.light_direction), lightAmbientCoeff=renderer.ambient,
                           lightDiffuseCoeff=renderer.diffuse, lightSpecularCoeff=renderer.specular, shadow=0)
        self._light.update(light or {})
        self._projection = self.client.computeProjectionMatrixFOV(
            fov=camera.fov_deg, aspect=1.0, nearVal=camera.near, farVal=camera.far)
        self.target_id = -1
        for body in bodies:  # created in the scene's order: the same bodies, the same ids and pixels
            if with_occluders or body.role != OCCLUDER:
                created = self._add(body)
                self.target_id = created if body.role == TARGET else self.target_id

    def _select_renderer(self, backend: str) -> int:
        if backend == "tiny":
            return pb.ER_TINY_RENDERER
        egl = pkgutil.get_loader("eglRenderer")
        if egl is None:
            raise RuntimeError("renderer.backend=egl: pybullet's eglRenderer plugin is not installed")
        self.client.loadPlugin(egl.get_filename(), "_eglRendererPlugin")
        return pb.ER_BULLET_HARDWARE_OPENGL

    def _add(self, body: Body) -> int:
        mesh = mesh_file(*body.mesh, uv=body.uv)
        shape = self.client.createVisualShape(
            pb.GEOM_MESH, fileName=str(mesh), meshScale=[1.0, 1.0, 1.0], rgbaColor=[*body.color, 1.0])
        created = self.client.createMultiBody(
            baseMass=0, baseVisualShapeIndex=shape, basePosition=list(body.position),
            baseOrientation=list(matrix_to_quaternion_xyzw(body.rotation)))
        if body.texture is not None:
            texture = self.client.loadTexture(str(texture_file(body.texture)))
            self.client.changeVisualShape(created, -1, textureUniqueId=texture)
        return created

    def capture(self, pose: Pose, with_mask: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """RGB (H, W, 3) uint8 from a camera pose, and the body-id mask if asked.

        TinyRenderer flips an internal state of its world on every image it makes: the same pose
        rendered twice in a row differs now and then by one level in one pixel (measured: 2 of
        333 views of a trajectory). A 1x1 image right after each one flips it back, so an image is
        a function of the world and the pose alone, never of the renders that came before
        (about 0.5 ms an image at 256 px, where one costs about 5 ms).
        """
        eye = pose.position
        view = self.client.computeViewMatrix(cameraEyePosition=list(eye),
                                             cameraTargetPosition=list(eye + pose.rotation[:, 2]),
                                             cameraUpVector=list(-pose.rotation[:, 1]))
        size = self.camera.image_size
        flags = 0 if with_mask else pb.ER_NO_SEGMENTATION_MASK
        _, _, rgba, _, seg = self.client.getCameraImage(size, size, viewMatrix=view, projectionMatrix=self._projection,
                                                        renderer=self._renderer, flags=flags, **self._light)
        if self._renderer == pb.ER_TINY_RENDERER:
            self.client.getCameraImage(1, 1, viewMatrix=view, projectionMatrix=self._projection,
                                       renderer=self._renderer, flags=pb.ER_NO_SEGMENTATION_MASK, **self._light)
        rgb = np.ascontiguousarray(np.reshape(rgba, (size, size, 4))[:, :, :3], dtype=np.uint8)
        return rgb, (np.reshape(seg, (size, size)) if with_mask else None)

    def close(self) -> None:
        self.client.disconnect()
