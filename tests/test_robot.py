"""The body under the camera: the Panda's kinematics against independent computations, its IK
over the Series 2 start box, eq. 1's mobility term, and the floating camera."""

import numpy as np
import pytest

from conftest import TINY, compose_config, compose_raw
from mts.geometry import Pose, rotvec_to_matrix
from mts.sim.panda import pose_error, rotation_vector
from mts.sim.table1 import start_pose


@pytest.fixture(scope="module")
def panda():
    return compose_config(["robot=panda"]).robot


def _configurations(panda, n=4):
    """Joint sets around the home joints, inside the limits (seeded)."""
    arm, rng = panda._arm, np.random.default_rng(3)
    for _ in range(n):
        q = arm.home.copy()
        q[:7] = np.clip(q[:7] + rng.uniform(-0.5, 0.5, 7), arm.lower + 0.05, arm.upper - 0.05)
        yield q


def test_the_jacobian_and_manipulability_agree_with_finite_differences_of_the_kinematics(panda):
    arm, eps = panda._arm, 1e-3  # pybullet computes in single precision: a step well above its rounding
    for q in _configurations(panda):
        columns = []
        for i in range(7):
            up, down = q.copy(), q.copy()
            up[i] += eps
            down[i] -= eps
            a, b = arm.camera_pose(up), arm.camera_pose(down)
            columns.append(np.concatenate([(a.position - b.position) / (2 * eps),
                                           rotation_vector(a.rotation @ b.rotation.T) / (2 * eps)]))
        numeric = np.column_stack(columns)
        np.testing.assert_allclose(arm.jacobian(q), numeric, atol=2e-3)
        independent = np.sqrt(np.linalg.det(numeric @ numeric.T)) / arm.home_manipulability
        assert arm.manipulability(q) == pytest.approx(independent, rel=0.02)


def test_ik_reaches_poses_of_the_series2_start_box_within_a_millimetre_and_a_degree(panda):
    cfg = compose_config(["+experiment=table3_series2", "robot=panda"])
    low, high = cfg.evaluation.start_offset
    rng = np.random.default_rng(0)
    for _ in range(12):
        base = start_pose(cfg.scene.start_position, rng.uniform(low, high, 3))
        target = Pose(base.rotation @ rotvec_to_matrix(rng.uniform(-0.1, 0.1, 3)), base.position)
        reached = panda.start(target)
        metres, degrees = pose_error(target, reached.pose)
        assert reached.stop is None and metres <= 1e-3 and degrees <= 1.0, (metres, degrees)
        assert reached.state["ik_residual_mm"] == pytest.approx(metres * 1e3)


def test_a_pose_out_of_reach_stops_the_arm_where_it_was(panda):
    start = start_pose([0.04, 0.59, 0.68], np.zeros(3))
    at_start = panda.start(start)
    far = panda.reach(Pose(start.rotation, start.position + np.array([1.5, 0.0, 0.0])))
    assert far.stop in ("unreachable", "joint_limit")
    assert pose_error(at_start.pose, far.pose)[0] < 1e-6  # the camera stayed at the pose it had reached


def test_3dmts_on_the_arm_with_w1_0_and_w2_1_climbs_manipulability():
    from mts.control.episode import run_episode
    from mts.control.methods import array_method, MethodContext
    from mts.sim.scenarios import eligible_trials
    from mts.config.setting import evaluation_setting
    from collections import Counter

    cfg = compose_config([*TINY, "robot=panda", "controller.w1=0", "controller.w2=1", "controller.grad_stop=0",
                          "controller.max_steps=12", "controller.step_gain=0.002"])
    setting = evaluation_setting(cfg)
    method = array_method(MethodContext(cfg, setting.segmentation), "3dmts", "3DMTS", 5)
    trial = next(iter(eligible_trials(cfg, setting, cfg.trials.seed, Counter(), 1, set())))
    with trial.scene as scene:
        result = run_episode(scene.render, method, scene.layout.start, cfg.controller, cfg.camera, body=cfg.robot)
    m = [rec.body["manipulability"] for rec in result.records]
    assert len(m) >= 6 and m[-1] > m[0] * 1.05, (result.stop_reason, m)
    assert sum(b >= a for a, b in zip(m, m[1:])) >= 0.8 * (len(m) - 1), m  # it rises step by step


def test_the_floating_camera_reaches_every_pose_exactly_and_records_no_state():
    floating = compose_config([]).robot
    pose = Pose(rotvec_to_matrix(np.array([0.1, -0.2, 0.3])), np.array([5.0, -3.0, 2.0]))
    assert floating.reach(pose).pose is pose and floating.reach(pose).state == {} and floating.mobility([pose]) is None


def test_on_the_floating_camera_each_pose_is_the_last_one_moved_by_the_update_rule_bit_for_bit():
    """The floating body changes nothing of the servo before bodies: the camera goes exactly where
    the update rule sends it, and no arm state is recorded."""
    from collections import Counter

    from mts.config.setting import evaluation_setting
    from mts.control.episode import run_episode
    from mts.control.methods import MethodContext, array_method
    from mts.sim.scenarios import eligible_trials

    cfg = compose_config([*TINY, "controller.max_steps=8"])
    setting = evaluation_setting(cfg)
    method = array_method(MethodContext(cfg, setting.segmentation), "3dmts", "3DMTS", 5)
    trial = next(iter(eligible_trials(cfg, setting, cfg.trials.seed, Counter(), 1, set())))
    with trial.scene as scene:
        records = run_episode(scene.render, method, scene.layout.start, cfg.controller, cfg.camera,
                              body=cfg.robot).records
    for before, after in zip(records, records[1:]):
        expected = before.pose.moved(cfg.controller.step_gain * before.grad, before.rotation)
        assert np.array_equal(after.pose.position, expected.position)
        assert np.array_equal(after.pose.rotation, expected.rotation)
    assert len(records) > 2 and all(rec.body == {} for rec in records)


def test_the_mobility_study_pairs_each_trial_with_its_w2_0_run(tmp_path):
    """Each job's w2 is read from its config record, however it was set."""
    import json

    import pandas as pd

    from mts.analysis.mobility_study import study
    from mts.core.errors import UserError

    def job(number, w2, lowest, final_size, stop, overrides):
        folder = tmp_path / f"{number}_job"
        (folder / ".hydra").mkdir(parents=True)
        (folder / ".hydra" / "overrides.yaml").write_text(overrides)
        (folder / ".hydra" / "config.yaml").write_text(f"controller:\n  w2: {w2}\n")
        (folder / "result.json").write_text(json.dumps({"status": "ok"}))
        pd.DataFrame({"trial": [0, 1], "method": "3dmts", "final_size": final_size, "final_occlusion": 0.0,
                      "stop_reason": stop}).to_csv(folder / "trials.csv", index=False)
        pd.DataFrame({"trial": [0, 0, 1, 1], "method": "3dmts", "step": [0, 1, 0, 1],
                      "manipulability": [1.0, lowest[0], 1.0, lowest[1]]}).to_csv(folder / "trajectories.csv",
                                                                                 index=False)

    # The w2 = 0 job took its w2 from the experiment file, so its overrides do not name it.
    job(0, 0.0, [0.5, 0.6], [0.30, 0.28], ["gradient_converged"] * 2, "[]\n")
    job(1, 0.1, [0.7, 0.5], [0.29, 0.27], ["gradient_converged", "joint_limit"], "- controller.w2=1e-1\n")
    row = study(tmp_path).set_index("w2").loc[0.1]
    assert row.higher_min_manipulability_share == 0.5 and row.arm_stops == 1
    assert row.final_size_drop_pp == pytest.approx(1.0)
    (tmp_path / "1_job" / ".hydra" / "config.yaml").write_text("controller: [w2,\n")  # not a config record
    with pytest.raises(UserError) as refused:
        study(tmp_path)
    assert "controller.w2" in str(refused.value) and len(str(refused.value).splitlines()) == 1


def test_the_reach_is_checked_once_where_the_config_is_validated_not_where_a_worker_builds(monkeypatch):
    from mts.config.schema import validate_config
    from mts.core.errors import ConfigError
    from mts.pipeline.components import built, validated
    from mts.sim.panda import Panda

    unreachable = compose_raw(["robot=panda", "robot.base_position=[-1.2,0.59,-0.125]"])
    with pytest.raises(ConfigError, match="robot.base_position"):
        validated(unreachable)
    solves = []
    monkeypatch.setattr(Panda, "check_reaches", lambda self, poses, key: solves.append(len(poses)))
    series2 = ["robot=panda", "evaluation.start_offset=[-0.05,0.05]"]
    validated(compose_raw(series2))
    assert solves == [8]  # the corners of the Series 2 start box, once
    built(validate_config(compose_raw(series2)))  # a worker, from the checked record
    assert solves == [8]
