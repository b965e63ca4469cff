"""Key postures and the spline: the plan the joint-torque controller tracks."""

import numpy as np
import pytest

from adonis_drake.model import ARM_JOINTS, JOINT_NAMES, make_adonis_diagram
from adonis_drake.planning.key_postures import load_joint_torque_postures, make_joint_torque_plan
from adonis_drake.tasks import load_task, model_limits_deg


@pytest.fixture(scope="module")
def setup():
    _, adonis = make_adonis_diagram()
    task = load_task()
    postures = load_joint_torque_postures(limits_deg=model_limits_deg(adonis))
    plan = make_joint_torque_plan(task, postures)
    return adonis, task, postures, plan, plan.trajectory()


def test_every_subtask_has_a_full_key_posture_with_a_note(setup):
    _, task, postures, _, _ = setup
    assert [p.subtask for p in postures.postures] == [s.id for s in task.subtasks]
    for p in postures.postures:
        assert set(p.joints_deg) == set(JOINT_NAMES) and p.note
        assert all(set(v.joints_deg) == set(JOINT_NAMES) and v.note for v in p.vias)
    # Around the head (7, 8) and across the body (9-12) the direct path is guarded by vias.
    assert all(postures.key_posture(k).vias for k in (7, 8, 9, 10, 11, 12))


def test_spline_ends_each_subtask_at_rest_on_its_key_posture(setup):
    _, task, postures, plan, traj = setup
    qdot = traj.MakeDerivative(1)
    for timing in plan.timings:
        np.testing.assert_allclose(traj.value(timing.end_s).ravel(), postures.goal_posture(timing.id), atol=1e-12)
        np.testing.assert_allclose(qdot.value(timing.end_s).ravel(), 0.0, atol=1e-9)


def test_spline_is_c2_at_via_knots(setup):
    _, _, _, plan, traj = setup
    qddot = traj.MakeDerivative(2)
    eps = 1e-7
    n_checked = 0
    for times in plan.segment_times:
        for t in times[1:-1]:
            np.testing.assert_allclose(qddot.value(t - eps), qddot.value(t + eps), atol=1e-3)
            n_checked += 1
    assert n_checked >= 10


def test_the_arm_that_is_not_dancing_holds_still(setup):
    _, task, _, plan, traj = setup
    for s, timing in zip(task.subtasks, plan.timings, strict=True):
        other = "left" if s.hand == "right" else "right"
        idx = [JOINT_NAMES.index(n) for n in ARM_JOINTS[other]] + list(range(6))
        samples = np.array([traj.value(t).ravel()[idx] for t in np.linspace(timing.start_s, timing.end_s, 15)])
        np.testing.assert_allclose(samples, np.tile(samples[0], (len(samples), 1)), atol=1e-12)


def test_joint_space_goals_are_the_key_postures(setup):
    _, task, postures, _, _ = setup
    for s in task.subtasks[:4]:
        key = postures.key_posture(s.id).joints_deg
        for name, angle in s.goal.joints_deg.items():
            assert key[name] == pytest.approx(angle, abs=0.5)


def test_cartesian_key_postures_put_the_palm_on_the_goal(setup):
    adonis, task, postures, _, _ = setup
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    for s in task.subtasks[4:]:
        plant.SetPositions(context, postures.goal_posture(s.id))
        p_WP = adonis.palm_frame(s.hand).CalcPoseInWorld(context).translation()
        X_WT = adonis.torso_frame().CalcPoseInWorld(context)
        p_WL = adonis.landmark_frame(s.goal.landmark).CalcPoseInWorld(context).translation()
        p_WG = p_WL + X_WT.rotation().matrix() @ np.array(s.goal.offset_T_m)
        assert np.linalg.norm(p_WP - p_WG) < 0.02, s.id
