"""One pybullet world of a scene: its bodies, with the occluders or without them.

Every world owns its own `BulletClient` in DIRECT mode (never the global pybullet client), so
several worlds live side by side without sharing state. The renderer backend (mts.sim.renderers)
hands the meshes to pybullet; any file a body needs (a texture, an EGL mesh) lives in a folder
of the world's own, removed once the bodies are made.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mts.config.schema import CameraConfig, RendererConfig
from mts.core.components import locate
from mts.core.files import write_bytes
from mts.geometry import Pose, matrix_to_quaternion_xyzw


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


def write_texture(image: np.ndarray, folder: Path) -> Path:
    """The RGB image as a PNG in `folder`, named by its content."""
    import cv2

    ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError("could not encode a texture")
    data = png.tobytes()
    path = folder / f"{hashlib.sha1(data).hexdigest()[:16]}.png"
    write_bytes(data, path)
    return path


class World:
    """A pybullet world holding a scene's bodies, with its occluders or without them."""

    def __init__(self, camera: CameraConfig, renderer: RendererConfig, bodies: tuple[Body, ...],
                 light: dict[str, Any] | None, with_occluders: bool) -> None:
        self.camera = camera
        with _quiet_c_output(1):  # pybullet's C side prints "argv[0]=" on every connect
            self.client = BulletClient(connection_mode=pb.DIRECT)
        self._backend = locate(renderer.backend)()
        self._renderer = self._backend.connect(self.client)
        self._light = dict(lightDirection=list(renderer.light_direction), lightAmbientCoeff=renderer.ambient,
                           lightDiffuseCoeff=renderer.diffuse, lightSpecularCoeff=renderer.specular, shadow=0)
        self._light.update(light or {})
        self._projection = self.client.computeProjectionMatrixFOV(
            fov=camera.fov_deg, aspect=1.0, nearVal=camera.near, farVal=camera.far)
        self.target_id = -1
        with tempfile.TemporaryDirectory(prefix="mts-world-") as files:
            for body in bodies:  # created in the scene's order: the same bodies, the same ids and pixels
                if with_occluders or body.role != OCCLUDER:
                    created = self._add(body, Path(files))
                    self.target_id = created if body.role == TARGET else self.target_id

    def _add(self, body: Body, files: Path) -> int:
        shape = self._backend.visual_shape(self.client, body, files)
        created = self.client.createMultiBody(
            baseMass=0, baseVisualShapeIndex=shape, basePosition=list(body.position),
            baseOrientation=list(matrix_to_quaternion_xyzw(body.rotation)))
        if body.texture is not None:
            texture = self.client.loadTexture(str(write_texture(body.texture, files)))
            self.client.changeVisualShape(created, -1, textureUniqueId=texture)
        return created

    def capture(self, pose: Pose, with_mask: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """RGB (H, W, 3) uint8 from a camera pose, and the body-id mask if asked.

        The backend's `after_image` follows each image (TinyRenderer's needs one: mts.sim.renderers).
        """
        eye = pose.position
        view = self.client.computeViewMatrix(cameraEyePosition=list(eye),
                                             cameraTargetPosition=list(eye + pose.rotation[:, 2]),
                                             cameraUpVector=list(-pose.rotation[:, 1]))
        size = self.camera.image_size
        flags = 0 if with_mask else pb.ER_NO_SEGMENTATION_MASK
        _, _, rgba, _, seg = self.client.getCameraImage(size, size, viewMatrix=view, projectionMatrix=self._projection,
                                                        renderer=self._renderer, flags=flags, **self._light)
        self._backend.after_image(self.client, view, self._projection, self._light)
        rgb = np.ascontiguousarray(np.reshape(rgba, (size, size, 4))[:, :, :3], dtype=np.uint8)
        return rgb, (np.reshape(seg, (size, size)) if with_mask else None)

    def close(self) -> None:
        self.client.disconnect()
