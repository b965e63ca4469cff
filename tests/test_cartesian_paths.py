"""The joint-torque `path: cartesian` plan (planning/cartesian_paths.py) by forward kinematics:
where a subtask has no via posture, the palm follows Flash & Hogan's closed-form straight
minimum-jerk move; where it has some, the palm passes each via palm and its squared jerk is within
a few percent of the via-point bound; the key postures are kept."""

import numpy as np
import pytest

from adonis_drake.controllers.joint_torque import JointTorqueConfig
from adonis_drake.controllers.plan import plan_settings, shared_postures
from adonis_drake.model import REPO_ROOT, make_adonis_diagram
from adonis_drake.planning.cartesian_paths import cartesian_postures
from adonis_drake.planning.key_postures import make_joint_torque_plan
from adonis_drake.planning.minimum_jerk import via_point_bound
from adonis_drake.sim.diagrams import make_macarena_diagram
from adonis_drake.sim.scenario import load_scenario
from adonis_drake.tasks import TaskError, load_task

pytestmark = [pytest.mark.slow, pytest.mark.oracle]
DANCE = REPO_ROOT / "tasks" / "macarena_ik.yaml"


@pytest.fixture(scope="module")
def plans():
    """(task, the joint-space plan, the Cartesian plan, a plant and its context)."""
    task = load_task(DANCE)
    postures = shared_postures(task)
    joint = make_joint_torque_plan(task, postures, time_scaling="minimum_jerk")
    cartesian = make_joint_torque_plan(task, cartesian_postures(task, postures, plan_settings()),
                                       time_scaling="minimum_jerk")
    _, adonis = make_adonis_diagram()
    return task, joint, cartesian, adonis, adonis.plant.CreateDefaultContext()


def _palm_path(adonis, context, trajectory, hand, times):
    def palm(t):
        adonis.plant.SetPositions(context, trajectory.value(t).ravel())
        return adonis.palm_frame(hand).CalcPoseInWorld(context).translation()
    return np.array([palm(t) for t in times])


def _distance_to_polyline(p: np.ndarray, points: np.ndarray) -> float:
    """Least distance from p to the segments joining consecutive `points` (at 3 m/s, 1 ms samples
    are 3 mm apart)."""
    a, b = points[:-1], points[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0.0, 1.0)
    return float(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)))


def test_without_vias_the_palm_moves_on_the_straight_minimum_jerk_line(plans):
    task, joint, cartesian, adonis, context = plans
    for k, s in enumerate(task.subtasks[:4]):  # 1-4: no via postures in the joint-space plan
        assert joint.segment_knots[k].shape[1] == 2
        t0, t1 = cartesian.segment_times[k][[0, -1]]
        trajectory = cartesian.subtask_trajectories()[k]
        times = np.linspace(t0, t1, 41)
        palm = _palm_path(adonis, context, trajectory, s.hand, times)
        u = (times - t0) / (t1 - t0)
        expected = palm[0] + np.outer(u**3 * (10 - 15 * u + 6 * u**2), palm[-1] - palm[0])
        assert np.max(np.linalg.norm(palm - expected, axis=1)) < 1e-3, s.id


def test_with_vias_the_palm_passes_them_at_nearly_the_via_point_bound(plans):
    task, joint, cartesian, adonis, context = plans
    step = 1e-3
    for k, s in enumerate(task.subtasks):
        vias = joint.segment_knots[k][:, 1:-1]
        if joint.segment_timed[k] or not vias.shape[1]:
            continue
        t0, t1 = cartesian.segment_times[k][[0, -1]]
        times = np.arange(t0, t1 + step / 2, step)
        palm = _palm_path(adonis, context, cartesian.subtask_trajectories()[k], s.hand, times)
        # The ends are the key postures; the palm passes every via palm of the joint-space plan.
        np.testing.assert_allclose(cartesian.segment_knots[k][:, [0, -1]], joint.segment_knots[k][:, [0, -1]])
        joint_palm = _palm_path(adonis, context, joint.subtask_trajectories()[k], s.hand, joint.segment_times[k])
        for p_via in joint_palm[1:-1]:
            assert _distance_to_polyline(p_via, palm) < 1e-3, s.id
        jerk = np.diff(palm, 3, axis=0) / step**3
        bound, _ = via_point_bound(joint_palm[0], joint_palm[1:-1], joint_palm[-1], t1 - t0)
        assert float(np.sum(jerk**2) * step) == pytest.approx(bound, rel=0.05), s.id


def test_an_unknown_path_is_refused_naming_the_field():
    scenario = load_scenario(REPO_ROOT / "scenarios" / "macarena_joint_torque.yaml")
    scenario.controller = JointTorqueConfig(path="geodesic")
    with pytest.raises(TaskError, match="path"):
        make_macarena_diagram(scenario)
