import numpy as np
import pytest

from mts.control.gradient import ArrayGradient, relative_differences
from conftest import compose_config
from mts.geometry import REFERENCE_INDEX, camera_array_offsets, reference_index

LAYOUTS = compose_config([]).camera.layouts  # the shipped camera file's


@pytest.mark.parametrize("radius, angle", [(0.07, 30.0), (0.12, 30.0), (0.05, 20.0)])
def test_linear_field_is_recovered_exactly(radius, angle):
    offsets = camera_array_offsets(radius, angle)
    estimator = ArrayGradient(offsets, w1=1.0, w2=0.0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        g = rng.normal(scale=20.0, size=3)
        p0 = rng.uniform(0.005, 0.3)
        sizes = p0 * (1.0 + offsets @ g)  # relative change is linear in the offset
        np.testing.assert_allclose(estimator(sizes, np.ones(9)), g, rtol=0, atol=1e-9)


def test_mobility_term_is_in_the_code_path():
    offsets = camera_array_offsets(0.07, 30.0)
    g_p, g_m = np.array([3.0, -2.0, 5.0]), np.array([-1.0, 4.0, 0.5])
    sizes, mobility = 0.02 * (1 + offsets @ g_p), 0.8 * (1 + offsets @ g_m)
    est = ArrayGradient(offsets, w1=0.7, w2=0.3)
    np.testing.assert_allclose(est(sizes, mobility), 0.7 * g_p + 0.3 * g_m, atol=1e-9)
    # a constant mobility (no arm) contributes nothing
    np.testing.assert_allclose(est(sizes, np.ones(9)), 0.7 * g_p, atol=1e-9)


def test_relative_differences_ignore_empty_views():
    values = np.array([0.0, 0.2, 0.1, 0.1, 0.1, 0.3, 0.1, 0.1, 0.05])
    d = relative_differences(values)
    assert d.shape == (8,)
    assert d[0] == 0.0  # p_i = 0: the view lost the fruit, no information
    assert d[1] == pytest.approx(1.0)
    assert d[-1] == pytest.approx(-0.5)
    values[REFERENCE_INDEX] = 0.0
    assert not relative_differences(values).any()


def test_bigger_fruit_to_the_right_pulls_the_camera_right():
    offsets = camera_array_offsets(0.07, 30.0)
    sizes = np.full(9, 0.02)
    sizes[[2, 5, 8]] = 0.03  # the a=+1 column (image right) sees more fruit
    grad = ArrayGradient(offsets, 1.0, 0.0)(sizes, np.ones(9))
    assert grad[0] > 0 and abs(grad[1]) < 1e-9


@pytest.mark.parametrize("layout, observed", [("grid9", [1, 1, 1]), ("plus5", [1, 1, 1]),
                                              ("row3", [1, 0, 1]), ("column3", [0, 1, 1])])
def test_each_array_layout_recovers_the_linear_field_along_the_directions_it_spans(layout, observed):
    offsets = camera_array_offsets(0.07, 30.0, LAYOUTS[layout])
    ref = reference_index(LAYOUTS[layout])
    np.testing.assert_array_equal(offsets[ref], 0.0)  # the reference camera is the end effector's
    estimator = ArrayGradient(offsets, w1=1.0, w2=0.0, reference_index=ref)
    g = np.array([12.0, -7.0, 3.0])
    sizes = 0.1 * (1.0 + offsets @ g)
    # A line of cameras sees no derivative across it: that component comes back as 0.
    np.testing.assert_allclose(estimator(sizes, np.ones(len(offsets))), g * observed, rtol=0, atol=1e-9)


def test_a_layout_is_a_list_of_cameras_with_the_reference_among_them():
    from mts.config.schema import ConfigError

    diagonal = compose_config(["+camera.layouts.cross5=[0,2,4,6,8]", "camera.layout=cross5"])
    assert reference_index(diagonal.camera.layouts["cross5"]) == 2
    with pytest.raises(ConfigError, match="camera.layouts.edge"):
        compose_config(["+camera.layouts.edge=[0,1,2]"])


def test_a_camera_that_lost_the_fruit_drops_its_mobility_part_too():
    """As the authors' code does: camera i's whole difference is 0 where it sees no fruit."""
    offsets = camera_array_offsets(0.07, 30.0)
    sizes, mobility = np.full(9, 0.02), 0.8 * (1 + offsets @ np.array([-1.0, 4.0, 0.5]))
    est = ArrayGradient(offsets, w1=0.5, w2=0.5)
    blind = sizes.copy()
    blind[0] = 0.0
    masked = mobility.copy()
    masked[0] = mobility[REFERENCE_INDEX]  # camera 0's mobility difference dropped by hand
    np.testing.assert_allclose(est(blind, mobility), est(np.where(blind == 0, 0.0, sizes), masked), atol=1e-12)
    assert not np.allclose(est(blind, mobility), est(sizes, mobility))
