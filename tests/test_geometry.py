import numpy as np
import pytest

from mts.geometry import (
    REFERENCE_INDEX, Pose, array_poses, camera_array_offsets, look_along, matrix_to_quaternion_xyzw,
    quaternion_xyzw_to_matrix, rotvec_to_matrix,
)


def test_array_offsets_match_the_reference_numbers():
    c = camera_array_offsets(0.07, 30.0)
    assert c.shape == (9, 3)
    np.testing.assert_allclose(c[REFERENCE_INDEX], 0.0, atol=1e-15)
    # edge cameras: 0.035 m sideways, 0.00938 m forward
    np.testing.assert_allclose(c[3], [-0.035, 0.0, 0.0093782], atol=1e-6)
    np.testing.assert_allclose(c[1], [0.0, -0.035, 0.0093782], atol=1e-6)
    # corner cameras: (±0.03031, ±0.035, 0.0175)
    np.testing.assert_allclose(c[8], [0.0303109, 0.035, 0.0175], atol=1e-6)
    # all on the sphere of radius r centred r ahead of the reference camera
    np.testing.assert_allclose(np.linalg.norm(c - [0, 0, 0.07], axis=1), 0.07, atol=1e-12)


def test_start_camera_looks_along_world_x_with_image_up_along_world_z():
    r = look_along(np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(r[:, 2], [1, 0, 0])  # optical axis
    np.testing.assert_allclose(r[:, 1], [0, 0, -1])  # image y points down
    np.testing.assert_allclose(r[:, 0], [0, -1, 0])  # image x points right
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_quaternion_round_trip_and_rotvec():
    rng = np.random.default_rng(3)
    for _ in range(20):
        r = rotvec_to_matrix(rng.normal(size=3))
        np.testing.assert_allclose(quaternion_xyzw_to_matrix(matrix_to_quaternion_xyzw(r)), r, atol=1e-12)
    np.testing.assert_allclose(rotvec_to_matrix(np.array([0, 0, np.pi / 2])) @ [1, 0, 0], [0, 1, 0], atol=1e-12)


def test_pose_moves_in_its_own_frame_and_array_cameras_stay_parallel():
    pose = Pose(look_along(np.array([1.0, 0.0, 0.0])), np.array([0.04, 0.59, 0.68]))
    moved = pose.moved(np.array([0.0, 0.0, 0.01]), np.zeros(3))  # 1 cm along the optical axis
    np.testing.assert_allclose(moved.position, [0.05, 0.59, 0.68])
    cams = array_poses(pose, camera_array_offsets(0.07, 30.0))
    assert all(np.array_equal(c.rotation, pose.rotation) for c in cams)
    np.testing.assert_allclose(cams[5].position - pose.position, [0.0093782, -0.035, 0.0], atol=1e-6)  # right = -y
