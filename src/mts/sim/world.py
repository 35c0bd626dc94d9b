"""One pybullet world of the scene: the fruit with its stem (and stalk), and the leaf if asked.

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
from pathlib import Path

import numpy as np

from mts.config.schema import CameraConfig, RendererConfig, SceneConfig
from mts.core.files import write_text
from mts.geometry import Pose, matrix_to_quaternion_xyzw, rotvec_to_matrix
from mts.sim import meshes

# The blade's local frame (length x, width y, normal z) mapped to world (y, z, x): the leaf faces
# the camera, which looks along world +x; the random angle then turns it about world x.
_LEAF_BASE = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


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


def mesh_file(vertices: np.ndarray, indices: np.ndarray) -> Path:
    """The mesh as an OBJ file named by its content, written once per machine."""
    text = meshes.obj_text(vertices, indices)
    folder = Path(tempfile.gettempdir()) / f"mts-meshes-{os.getuid()}"
    path = folder / f"{hashlib.sha1(text.encode()).hexdigest()[:16]}.obj"
    if not path.exists():
        folder.mkdir(parents=True, exist_ok=True)
        write_text(text, path)
    return path


class World:
    """A pybullet world holding the scene's plant, with or without the occluding leaf."""

    def __init__(self, scene: SceneConfig, camera: CameraConfig, renderer: RendererConfig,
                 leaf_position: np.ndarray, leaf_angle: float, with_leaf: bool) -> None:
        self.cfg, self.camera = scene, camera
        with _quiet_c_output(1):  # pybullet's C side prints "argv[0]=" on every connect
            self.client = BulletClient(connection_mode=pb.DIRECT)
        self._renderer = self._select_renderer(renderer.backend)
        self._light = dict(lightDirection=list(renderer.light_direction), lightAmbientCoeff=renderer.ambient,
                           lightDiffuseCoeff=renderer.diffuse, lightSpecularCoeff=renderer.specular, shadow=0)
        self._projection = self.client.computeProjectionMatrixFOV(
            fov=camera.fov_deg, aspect=1.0, nearVal=camera.near, farVal=camera.far)
        self.fruit_id = self._add_fruit()
        if with_leaf:
            rotation = rotvec_to_matrix(np.array([leaf_angle, 0.0, 0.0])) @ _LEAF_BASE
            leaf = scene.leaf
            self._body(meshes.leaf_blade(leaf.length, leaf.width, leaf.cup), leaf.color, leaf_position, rotation)

    def _select_renderer(self, backend: str) -> int:
        if backend == "tiny":
            return pb.ER_TINY_RENDERER
        egl = pkgutil.get_loader("eglRenderer")
        if egl is None:
            raise RuntimeError("renderer.backend=egl: pybullet's eglRenderer plugin is not installed")
        self.client.loadPlugin(egl.get_filename(), "_eglRendererPlugin")
        return pb.ER_BULLET_HARDWARE_OPENGL

    def _body(self, mesh: tuple[np.ndarray, np.ndarray], color: list[float],
              position: np.ndarray, rotation: np.ndarray = np.eye(3)) -> int:
        shape = self.client.createVisualShape(
            pb.GEOM_MESH, fileName=str(mesh_file(*mesh)), meshScale=[1.0, 1.0, 1.0], rgbaColor=[*color, 1.0])
        return self.client.createMultiBody(
            baseMass=0, baseVisualShapeIndex=shape, basePosition=list(position),
            baseOrientation=list(matrix_to_quaternion_xyzw(rotation)))

    def _add_fruit(self) -> int:
        fruit = self.cfg.fruit
        centre = np.asarray(fruit.position, dtype=float)
        body = self._body(meshes.sweet_pepper(fruit.width, fruit.height, fruit.lobes, fruit.lobe_depth),
                          fruit.color, centre)
        # The stem rises from the dimple on top, bending back towards the plant stalk.
        stem_base = centre + np.array([0.0, 0.0, 0.36 * fruit.height])
        self._body(meshes.cylinder(0.006, 0.035), fruit.stem_color, stem_base,
                   rotvec_to_matrix(np.array([0.0, 0.35, 0.0])))
        if fruit.stalk:
            stalk_base = centre + np.array([0.07, 0.0, -0.35])
            self._body(meshes.cylinder(0.009, 0.8), fruit.stem_color, stalk_base)
        return body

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
