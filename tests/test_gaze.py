"""The head's gaze (`!LookAt`): the planner turns the neck alone, so that the eyes look at the
target, checked here by Drake's forward kinematics of the eyes' frame (not the planner's gaze
constraint); the rest of the posture is what the dance without the gaze plans."""

import math

import numpy as np
import pytest

from adonis_drake.model import JOINT_NAMES, make_adonis_diagram
from adonis_drake.planning.ik_postures import GAZE_CONES_DEG, NECK_JOINTS, IkPlanner
from adonis_drake.tasks import load_task, model_limits_deg

NECK = [JOINT_NAMES.index(n) for n in NECK_JOINTS]
RAISE = "!Posture {hand: right, joints_deg: {right_shoulder_flexion: 90}}"
TO_HIP = "!Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}"


def _step(k: int, primitive: str, gaze: str) -> str:
    do = f"!Together {{parts: [{primitive}, {gaze}]}}" if gaze else primitive
    return f"  - {{id: {k}, duration_s: 0.8, do: {do}}}\n"


@pytest.fixture(scope="module")
def adonis():
    return make_adonis_diagram()[1]


def _key_postures(tmp_path, adonis, name: str, gaze_1: str, gaze_2: str):
    path = tmp_path / f"{name}.yaml"
    path.write_text("name: gaze\nsteps:\n" + _step(1, RAISE, gaze_1) + _step(2, TO_HIP, gaze_2))
    task = load_task(path, limits_deg=model_limits_deg(adonis))
    return task, IkPlanner(task, dance_path=path).key_postures()


def _look_error_deg(adonis, q: np.ndarray, p_W_target) -> float:
    """The angle between the eyes' +x and the line from the eyes to the target at q, deg."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    X_WE = plant.GetFrameByName("eyes").CalcPoseInWorld(context)
    to_target = np.asarray(p_W_target(context)) - X_WE.translation()
    return math.degrees(math.acos(X_WE.rotation().matrix()[:, 0] @ to_target / np.linalg.norm(to_target)))


@pytest.mark.oracle
def test_a_gaze_turns_the_neck_alone_and_the_eyes_look_at_the_palm(tmp_path, adonis):
    """A raised right arm, then the left hand to the hip: looked at, each palm is within the
    planner's narrowest cone of the eyes' line of sight; every joint but the neck's is as planned
    without the gaze."""
    _, looking = _key_postures(tmp_path, adonis, "looking", "!LookAt {at: right_palm}", "!LookAt {at: left_palm}")
    _, plain = _key_postures(tmp_path, adonis, "plain", "", "")
    others = [i for i in range(len(JOINT_NAMES)) if i not in NECK]
    for q, q_plain in zip(looking, plain, strict=True):
        # The same arm problem, solved from a head turned elsewhere: equal to the solver's tolerance.
        np.testing.assert_allclose(q[others], q_plain[others], atol=1e-6)
        assert np.linalg.norm(q[NECK] - q_plain[NECK]) > math.radians(5)  # the head did turn
    for q, hand in zip(looking, ("right", "left"), strict=True):
        palm = adonis.palm_frame(hand)
        error = _look_error_deg(adonis, q, lambda c, palm=palm: palm.CalcPoseInWorld(c).translation())
        # The first step's palm is in plain sight: the narrowest cone; the hip is below the chin's
        # reach (the neck's flexion at its limit): looked toward within a wider one.
        assert error <= (GAZE_CONES_DEG[0] if hand == "right" else GAZE_CONES_DEG[-1]) + 1e-3, (hand, error)


@pytest.mark.oracle
def test_a_gaze_ahead_keeps_the_head_upright_and_forward(tmp_path, adonis):
    """A landmark plus an offset: a point 1 m in front of the eyes at their height is looked at with
    the head within the narrowest cone of straight ahead (no tilt to the side)."""
    ahead = "!LookAt {at: sternum, offset_T_m: [1.0, 0.0, 0.23]}"
    _, looking = _key_postures(tmp_path, adonis, "ahead", ahead, ahead)
    for q in looking:
        assert abs(math.degrees(q[JOINT_NAMES.index("neck_lateral_bend")])) <= GAZE_CONES_DEG[0]
        plant = adonis.plant
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, q)
        forward = plant.GetFrameByName("eyes").CalcPoseInWorld(context).rotation().matrix()[:, 0]
        assert math.degrees(math.acos(forward[0])) <= GAZE_CONES_DEG[0] + 0.5
