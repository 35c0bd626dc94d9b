"""The simulated scene: a sweet pepper behind a randomly placed leaf, rendered by pybullet.

Every scene owns its own `BulletClient` in DIRECT mode (never the global pybullet client), so
several scenes can live in one process or in worker processes without sharing state. All
randomness comes from the scene seed through an explicit numpy Generator (`draw_layout`).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pkgutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb
from pybullet_utils.bullet_client import BulletClient

from mts.geometry import Pose, look_along, rotvec_to_matrix, matrix_to_quaternion_xyzw
from mts.schema import CameraConfig, RendererConfig, SceneConfig
from mts.sim import meshes

_PARKED = (0.0, 0.0, -100.0)  # where the leaf waits while the unoccluded fruit is measured


@contextlib.contextmanager
def _quiet_stdout():
    """Silence output written straight to file descriptor 1 by C code."""
    sys.stdout.flush()
    saved = os.dup(1)
    with open(os.devnull, "w") as devnull:
        os.dup2(devnull.fileno(), 1)
        try:
            yield
        finally:
            os.dup2(saved, 1)
            os.close(saved)


def mesh_file(vertices: np.ndarray, indices: np.ndarray) -> Path:
    """The mesh as an OBJ file named by its content, written once per machine (atomically)."""
    text = meshes.obj_text(vertices, indices)
    folder = Path(tempfile.gettempdir()) / f"mts-meshes-{os.getuid()}"
    path = folder / f"{hashlib.sha1(text.encode()).hexdigest()[:16]}.obj"
    if not path.exists():
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{path.name}.{os.getpid()}.tmp"
        tmp.write_text(text)
        os.replace(tmp, path)
    return path


@dataclass(frozen=True)
class SceneLayout:
    """Everything random about one scene, drawn from its seed."""

    seed: int
    leaf_position: np.ndarray
    leaf_angle: float  # rotation of the blade about the world x axis (the viewing axis), rad
    start: Pose


def draw_layout(cfg: SceneConfig, seed: int) -> SceneLayout:
    """Draw the leaf pose and the start pose of one scene (paper Table 1 ranges).

    The draw order is fixed and the start offset is always drawn, so a scene seed gives the same
    leaf whatever the start-offset range (Series 1 and 2 share leaf poses for a seed).
    """
    rng = np.random.default_rng(seed)
    leaf = cfg.leaf
    dz = rng.uniform(*leaf.vertical_offset)
    dy = rng.uniform(*leaf.horizontal_offset)
    angle = rng.uniform(*leaf.angle_offset)
    start_delta = rng.uniform(cfg.start_offset[0], cfg.start_offset[1], size=3)
    leaf_position = np.asarray(leaf.reference_position, dtype=float) + np.array([0.0, dy, dz])
    start = Pose(rotation=look_along(np.array([1.0, 0.0, 0.0])),
                 position=np.asarray(cfg.start_position, dtype=float) + start_delta)
    return SceneLayout(seed=seed, leaf_position=leaf_position, leaf_angle=float(angle), start=start)


# The blade's local frame (length x, width y, normal z) mapped to world (y, z, x): the leaf faces
# the camera, which looks along world +x; the random angle then turns it about world x.
_LEAF_BASE = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


class Scene:
    """One pybullet world holding the fruit, its stem (and stalk) and the occluding leaf."""

    def __init__(self, scene: SceneConfig, camera: CameraConfig, renderer: RendererConfig,
                 layout: SceneLayout) -> None:
        self.cfg = scene
        self.camera = camera
        self.layout = layout
        with _quiet_stdout():  # pybullet's C side prints "argv[0]=" on every connect
            self.client = BulletClient(connection_mode=pb.DIRECT)
        self._renderer = self._select_renderer(renderer.backend)
        self._light = dict(
            lightDirection=list(renderer.light_direction),
            lightAmbientCoeff=renderer.ambient,
            lightDiffuseCoeff=renderer.diffuse,
            lightSpecularCoeff=renderer.specular,
            shadow=0,
        )
        self._projection = self.client.computeProjectionMatrixFOV(
            fov=camera.fov_deg, aspect=1.0, nearVal=camera.near, farVal=camera.far)
        self.fruit_id = self._add_fruit()
        self.leaf_id = self._add_leaf()
        self._leaf_pose = self.client.getBasePositionAndOrientation(self.leaf_id)

    # -- building -------------------------------------------------------------------------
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

    def _add_leaf(self) -> int:
        leaf = self.cfg.leaf
        rotation = rotvec_to_matrix(np.array([self.layout.leaf_angle, 0.0, 0.0])) @ _LEAF_BASE
        return self._body(meshes.leaf_blade(leaf.length, leaf.width, leaf.cup), leaf.color,
                          self.layout.leaf_position, rotation)

    # -- rendering ------------------------------------------------------------------------
    def _capture(self, pose: Pose, with_mask: bool) -> tuple[np.ndarray, np.ndarray | None]:
        eye = pose.position
        view = self.client.computeViewMatrix(
            cameraEyePosition=list(eye),
            cameraTargetPosition=list(eye + pose.rotation[:, 2]),
            cameraUpVector=list(-pose.rotation[:, 1]))
        size = self.camera.image_size
        flags = 0 if with_mask else pb.ER_NO_SEGMENTATION_MASK
        _, _, rgba, _, seg = self.client.getCameraImage(
            size, size, viewMatrix=view, projectionMatrix=self._projection,
            renderer=self._renderer, flags=flags, **self._light)
        rgb = np.ascontiguousarray(np.reshape(rgba, (size, size, 4))[:, :, :3], dtype=np.uint8)
        mask = np.reshape(seg, (size, size)) if with_mask else None
        return rgb, mask

    def render(self, pose: Pose) -> np.ndarray:
        """RGB image (H, W, 3) uint8 seen from a camera pose."""
        return self._capture(pose, with_mask=False)[0]

    def render_with_mask(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        """RGB image and the simulator's ground-truth fruit mask (bool) from a camera pose."""
        rgb, seg = self._capture(pose, with_mask=True)
        return rgb, seg == self.fruit_id

    def fruit_pixels(self, pose: Pose, with_leaf: bool = True) -> int:
        """Ground-truth count of fruit pixels, with the leaf in place or parked out of view."""
        if with_leaf:
            return int(self.render_with_mask(pose)[1].sum())
        self.client.resetBasePositionAndOrientation(self.leaf_id, _PARKED, self._leaf_pose[1])
        try:
            return int(self.render_with_mask(pose)[1].sum())
        finally:
            self.client.resetBasePositionAndOrientation(self.leaf_id, *self._leaf_pose)

    def occlusion(self, pose: Pose) -> float:
        """1 - visible / unoccluded fruit pixels at this pose (1.0 if the fruit is out of view)."""
        unoccluded = self.fruit_pixels(pose, with_leaf=False)
        if unoccluded == 0:
            return 1.0
        return 1.0 - self.fruit_pixels(pose, with_leaf=True) / unoccluded

    def close(self) -> None:
        self.client.disconnect()

    def __enter__(self) -> "Scene":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
