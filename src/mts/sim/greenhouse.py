"""A greenhouse, not a leaf: a procedural sweet-pepper plant drawn from a seed.

A main stem behind the target carries leaves on petioles (one of them hangs in front of the
target, placed with Table 1's ranges); neighbouring fruit hang beside the target; a generated
greenhouse wall (glazing bars over rows of plants) and floor close the view; the light's
direction and intensity vary per scene. Every range is in conf/scene/greenhouse.yaml. Only the
target is TARGET; its own stem and the main stem are PLANT; every other body is an OCCLUDER, so
the occlusion counts whatever hides the target, neighbouring fruit included.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from mts.sim.greenhouse_keys import FruitKind, GreenhouseConfig, LeafKind
from mts.sim import meshes
from mts.sim.scene import SceneLayout
from mts.sim.table1 import LEAF_BASE, fruit_bodies, start_pose
from mts.geometry import matrix_to_quaternion_xyzw, rotvec_to_matrix
from mts.sim.world import OCCLUDER, PLANT, TARGET, Body

GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))  # phyllotaxis: successive leaves turn by about 137.5 degrees
WALL_SIZE = (4.0, 3.0)  # m, wide and high enough to fill the view from any start


def _frame(axis: np.ndarray) -> np.ndarray:
    """A rotation whose local z is `axis` (a cylinder's length)."""
    axis = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, axis)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(axis, x), axis])


def _cylinder_between(start: np.ndarray, end: np.ndarray, radius: float, color, role: str) -> Body:
    span = end - start
    return Body(meshes.cylinder(radius, float(np.linalg.norm(span))), tuple(color), start, _frame(span), role=role)


def _colour(rng: np.random.Generator, low: list[float], high: list[float]) -> tuple[float, ...]:
    return tuple(float(c) for c in rng.uniform(low, high))


def _fruit(rng: np.random.Generator, kind: FruitKind, centre: np.ndarray, role: str) -> tuple[list[Body], float]:
    width = float(rng.uniform(*kind.width))
    height = width * float(rng.uniform(*kind.height_ratio))
    lobes = int(rng.integers(kind.lobes[0], kind.lobes[1] + 1))
    depth = float(rng.uniform(*kind.lobe_depth))
    return fruit_bodies(centre, width, height, lobes, depth, list(_colour(rng, kind.color_low, kind.color_high)),
                        kind.stem_color, role), width


def _leaf(rng: np.random.Generator, kind: LeafKind) -> tuple[tuple, float, tuple[float, ...]]:
    length = float(rng.uniform(*kind.length))
    mesh = meshes.leaf_blade(length, length * float(rng.uniform(*kind.width_ratio)), float(rng.uniform(*kind.cup)))
    return mesh, length, _colour(rng, kind.color_low, kind.color_high)


def wall_texture(seed: int, size: tuple[int, int] = (384, 512)) -> np.ndarray:
    """A greenhouse wall: glazing bars over hazy rows of plants (greens and greys, never red)."""
    rng = np.random.default_rng(seed)
    height, width = size
    rows = np.linspace(0.0, 1.0, height)[:, None, None]
    image = ((1 - rows) * np.array([205, 215, 210]) + rows * np.array([120, 150, 110])) * np.ones((1, width, 1))
    for row, scale in ((0.45, 0.5), (0.6, 0.75), (0.78, 1.0)):  # far rows higher and smaller
        for _ in range(int(70 * scale + 30)):
            centre = (int(rng.uniform(0, width)), int(rng.normal(row, 0.05) * height))
            axes = (int(rng.uniform(6, 22) * scale), int(rng.uniform(4, 14) * scale))
            green = np.array([rng.uniform(30, 90), rng.uniform(90, 160), rng.uniform(30, 80)]) * (0.6 + 0.4 * scale)
            cv2.ellipse(image, centre, axes, float(rng.uniform(0, 180)), 0, 360, green.tolist(), -1)
    for x in np.arange(rng.uniform(0, 60), width, 96):  # vertical glazing bars
        cv2.rectangle(image, (int(x), 0), (int(x) + 5, height), (225, 228, 225), -1)
    for y in (int(0.12 * height), int(0.35 * height)):
        cv2.rectangle(image, (0, y), (width, y + 4), (225, 228, 225), -1)
    noise = rng.normal(0.0, 6.0, image.shape)
    return np.clip(image + noise, 0, 255).astype(np.uint8)


def floor_texture(seed: int, size: tuple[int, int] = (256, 256)) -> np.ndarray:
    """Soil with a lighter concrete path along the row."""
    rng = np.random.default_rng(seed + 10_000)
    image = np.ones((*size, 3)) * np.array([105, 85, 62]) + rng.normal(0.0, 12.0, (*size, 3))
    image[:, size[1] // 3: size[1] // 2] = np.array([170, 168, 160]) + rng.normal(0.0, 5.0, (size[0], size[1] // 2
                                                                                              - size[1] // 3, 3))
    return np.clip(image, 0, 255).astype(np.uint8)


@dataclass
class GreenhouseScene(GreenhouseConfig):
    def draw(self, seed: int, start_offset: tuple[float, float]) -> SceneLayout:
        """The plant, the neighbours, the light and the start of one scene. The draw order is
        fixed and the start offset is drawn last, so a seed gives the same plant whatever the
        start-offset range."""
        rng = np.random.default_rng(seed)
        target = np.asarray(self.target_position, dtype=float)
        stem = self.stem
        stem_x, stem_y = target[0] + stem.offset, target[1]
        bodies, _ = _fruit(rng, self.fruit[int(rng.integers(len(self.fruit)))], target, TARGET)
        bodies.append(_cylinder_between(np.array([stem_x, stem_y, stem.bottom]), np.array([stem_x, stem_y, stem.top]),
                                        stem.radius, stem.color, PLANT))
        columns: dict[str, float] = {}
        # The occluding leaf: Table 1's placement, its petiole running back to the stem.
        occ = self.occluder
        dz, dy = rng.uniform(*occ.vertical_offset), rng.uniform(*occ.horizontal_offset)
        angle = float(rng.uniform(*occ.angle_offset))
        centre = np.asarray(occ.reference_position, dtype=float) + np.array([0.0, dy, dz])
        rotation = rotvec_to_matrix(np.array([angle, 0.0, 0.0])) @ LEAF_BASE
        mesh, length, colour = _leaf(rng, self.leaves[int(rng.integers(len(self.leaves)))])
        bodies.append(Body(mesh, colour, centre, rotation, role=OCCLUDER))
        base = centre - 0.5 * length * rotation[:, 0]
        bodies.append(_cylinder_between(base, np.array([stem_x, stem_y, base[2]]), 0.003, colour, OCCLUDER))
        columns.update({"leaf_x": centre[0], "leaf_y": centre[1], "leaf_z": centre[2], "leaf_angle": angle})
        # The other leaves, up the stem in phyllotaxis.
        n_leaves = int(rng.integers(self.leaf_count[0], self.leaf_count[1] + 1))
        heights = np.sort(rng.uniform(stem.bottom + 0.1, stem.top - 0.05, size=n_leaves - 1))
        turn = rng.uniform(0.0, 2 * np.pi)
        for i, z in enumerate(heights, start=1):
            kind = self.leaves[int(rng.integers(len(self.leaves)))]
            azimuth = turn + i * GOLDEN_ANGLE + rng.normal(0.0, 0.2)
            droop = float(rng.uniform(*kind.droop))
            out = np.array([np.cos(droop) * np.cos(azimuth), np.cos(droop) * np.sin(azimuth), -np.sin(droop)])
            petiole = float(rng.uniform(*kind.petiole))
            mesh, length, colour = _leaf(rng, kind)
            up = np.array([0.0, 0.0, 1.0]) - out[2] * out
            normal = rotvec_to_matrix(out * rng.uniform(-0.5, 0.5)) @ (up / np.linalg.norm(up))
            rotation = np.column_stack([out, np.cross(normal, out), normal])
            node = np.array([stem_x, stem_y, z])
            bodies.append(_cylinder_between(node, node + petiole * out, 0.003, colour, OCCLUDER))
            centre = node + (petiole + 0.5 * length) * out
            bodies.append(Body(mesh, colour, centre, rotation, role=OCCLUDER))
            q = matrix_to_quaternion_xyzw(rotation)
            columns.update({f"leaf_{i}_{k}": v for k, v in zip(("x", "y", "z", "qx", "qy", "qz", "qw"), (*centre, *q))})
        # Neighbouring fruit beside the target, none inside it or inside each other.
        placed = [(target, 0.0)]
        n_neighbours = int(rng.integers(self.neighbours.count[0], self.neighbours.count[1] + 1))
        for j in range(1, n_neighbours + 1):
            kind = self.fruit[int(rng.integers(len(self.fruit)))]
            for _ in range(20):  # a fixed number of tries keeps the draw order fixed
                r, theta = rng.uniform(*self.neighbours.distance), rng.uniform(0.0, 2 * np.pi)
                centre = target + np.array([rng.uniform(*self.neighbours.depth), r * np.cos(theta), r * np.sin(theta)])
                if all(np.linalg.norm(centre - c) >= self.neighbours.distance[0] for c, _ in placed):
                    break
            else:
                continue
            fruit, width = _fruit(rng, kind, centre, OCCLUDER)
            bodies += fruit
            placed.append((centre, width))
            columns.update({f"neighbour_{j}_{k}": v for k, v in zip("xyz", centre)})
        columns.update({"fruit_x": target[0], "fruit_y": target[1], "fruit_z": target[2]})
        # The greenhouse behind the plant and the floor below it.
        variant = int(rng.integers(self.backdrop.variants))
        verts, faces, uv = meshes.panel(*WALL_SIZE)
        wall = np.column_stack([[0.0, -1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])  # faces the camera, up is up
        bodies.append(Body((verts, faces), (1.0, 1.0, 1.0), np.array([self.backdrop.distance, target[1], target[2]]),
                           wall, OCCLUDER, uv, wall_texture(variant)))
        verts, faces, uv = meshes.panel(self.backdrop.distance, WALL_SIZE[0])
        bodies.append(Body((verts, faces), (1.0, 1.0, 1.0), np.array([0.5 * self.backdrop.distance, target[1], 0.0]),
                           rotvec_to_matrix(np.array([0.0, 0.0, np.pi / 2])), OCCLUDER, uv, floor_texture(variant)))
        # The light of this scene.
        light = self.light
        azimuth, elevation = rng.uniform(*light.azimuth), rng.uniform(*light.elevation)
        diffuse, ambient = float(rng.uniform(*light.diffuse)), float(rng.uniform(*light.ambient))
        direction = [-np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
        columns.update({"light_azimuth": azimuth, "light_elevation": elevation, "light_diffuse": diffuse,
                        "light_ambient": ambient})
        start_delta = rng.uniform(start_offset[0], start_offset[1], size=3)
        return SceneLayout(seed=seed, start=start_pose(self.start_position, start_delta), bodies=tuple(bodies),
                           columns=columns, light={"lightDirection": [float(v) for v in direction],
                                                   "lightDiffuseCoeff": diffuse, "lightAmbientCoeff": ambient})
