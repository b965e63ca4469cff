"""The force field's orientation mode (the orientation issue): palm orientations on control points,
how they are refused when bad, how the sequencer combines the rotational bases, and how the
derived plan splits large turns. The whole dance in orientation mode is checked in
test_reproduction (it is `make run`'s third run).

Oracles: the rotation's angle and axis by the trace and skew-part formulas (not Drake's AngleAxis,
which the law uses), the minimum-jerk bell by bisection, symmetry for "toward_body".
"""

import dataclasses
import math

import numpy as np
import pytest
from oracles import angle_axis, min_jerk_speed_at_remaining_fraction

from adonis_drake.controllers.force_field import ForceFieldConfig
from adonis_drake.controllers.force_field.builder import control_points, plan
from adonis_drake.controllers.force_field.sequencer import HandsSeen, Sequencer
from adonis_drake.model import NUM_DOF, REPO_ROOT, make_adonis_diagram
from adonis_drake.planning.field_control_points import MAX_STEP_DEG
from adonis_drake.planning.field_plan import inward_trunk_normal_W
from adonis_drake.planning.targets import PalmTarget
from adonis_drake.sim.scenario import load_scenario, validate_scenario
from adonis_drake.tasks import TaskError, load_task

IK_DANCE = REPO_ROOT / "tasks" / "macarena_ik.yaml"
ORIENTATION = ForceFieldConfig(control_points_path="", orientation_fields=True)


def _target_R(target: PalmTarget) -> np.ndarray:
    """The palm frame a target with a thumb names: x the thumb's part across the normal, z the normal."""
    z = target.normal_W / np.linalg.norm(target.normal_W)
    x = target.thumb_W - (target.thumb_W @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _torque(R_WP, w_WP, target: PalmTarget, Theta, config: ForceFieldConfig) -> np.ndarray:
    """c_r (a g(theta) - w) by the independent routes."""
    axis, angle = angle_axis(_target_R(target) @ R_WP.T)
    shape = min_jerk_speed_at_remaining_fraction(min(angle / Theta, 1.0))
    bell = Theta / config.turn_reach_time_s * max(shape, config.turn_bell_floor * 1.875)
    speed = min(config.turn_final_gain_per_s * angle, bell)
    return config.turn_gain_N_m_s_rad * (axis * speed - w_WP)


# ----- bad input: refused naming the file and the field, before anything is built -----

GOAL_1 = "points: [{kind: goal, arm_servo_deg: {shoulder_rotation: 15}}]"


@pytest.mark.parametrize("palm,orientation,field,expect", [
    ("palm_normal: sideways", True, "palm_normal", "unknown palm normal 'sideways'"),
    ("palm_normal_T: [0.0, 0.0, 0.0]", True, "palm_normal_T", "nonzero vector"),
    ("palm_normal_T: [0.0, .nan, 1.0]", True, "palm_normal_T", "nonzero vector"),
    ("palm_normal: down, thumb_T: [0.0, 0.05, -1.0]", True, "thumb_T", "within 10 deg of the palm normal"),
    ("palm_normal: up, thumb_T: [0.0, 0.0, 0.0]", True, "thumb_T", "nonzero vector"),
    ("thumb_T: [1.0, 0.0, 0.0]", True, "thumb_T", "needs a palm normal"),
    ("palm_normal: down, palm_normal_T: [0.0, 0.0, -1.0]", True, "palm_normal_T", "not both"),
    ("palm_normal: down", False, "palm_normal", "orientation_fields: true"),
])
def test_a_bad_palm_orientation_names_the_file_and_the_field(tmp_path, palm, orientation, field, expect):
    text = (REPO_ROOT / "tasks" / "macarena_force_field.yaml").read_text()
    assert GOAL_1 in text
    points = tmp_path / "points.yaml"
    points.write_text(text.replace(GOAL_1, GOAL_1.replace("kind: goal,", f"kind: goal, {palm},"), 1))
    scenario = tmp_path / "s.yaml"
    scenario.write_text(f"controller: !ForceFieldConfig\n  control_points_path: {points}\n"
                        f"  orientation_fields: {'true' if orientation else 'false'}\n")
    with pytest.raises(TaskError, match=expect) as info:
        validate_scenario(load_scenario(scenario), scenario)
    assert str(points) in str(info.value) and field in str(info.value.field)


@pytest.mark.parametrize("body,field", [
    ("  turn_tolerance_deg: -5.0\n", "turn_tolerance_deg"),
    ("  via_turn_tolerance_deg: .nan\n", "via_turn_tolerance_deg"),
    ("  released_wrist_damping: -1.0\n", "released_wrist_damping"),
    ("  turn_final_gain_per_s: .nan\n", "turn_final_gain_per_s"),
    ("  servo_gains:\n    kp: {right_wrist_pronation: 10.0}\n", "servo_gains"),
])
def test_a_bad_orientation_setting_names_the_file_and_the_field(tmp_path, body, field):
    path = tmp_path / "bad.yaml"
    path.write_text("controller: !ForceFieldConfig\n  orientation_fields: true\n" + body)
    with pytest.raises(TaskError) as info:
        validate_scenario(load_scenario(path), path)
    assert str(path) in str(info.value) and field in str(info.value.field)


# ----- targets -----

@pytest.mark.oracle
def test_toward_body_faces_into_the_chest_from_in_front_of_it():
    """From a point straight in front of the torso shape's centre, the nearest trunk surface is its
    front, and by the shape's symmetry the way into the body is straight back (-x)."""
    diagram, adonis = make_adonis_diagram()
    plant, inspector = adonis.plant, adonis.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    (geometry,) = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("torso"))
    X_WG = plant.GetBodyByName("torso").body_frame().CalcPoseInWorld(context).multiply(
        inspector.GetPoseInFrame(geometry))
    p_W = X_WG.translation() + [0.35, 0.0, 0.0]
    (normal,) = inward_trunk_normal_W([p_W])
    np.testing.assert_allclose(normal, [-1.0, 0.0, 0.0], atol=1e-6)


@pytest.fixture(scope="module")
def orientation_plan():
    _, adonis = make_adonis_diagram()
    task = load_task(IK_DANCE)
    return task, plan(ORIENTATION, adonis, task), adonis


@pytest.mark.oracle
def test_the_derived_points_turn_the_palm_by_at_most_the_split_angle_and_end_on_the_dances_words(orientation_plan):
    """Orientation mode dances all fourteen; every point of every moving hand names a full
    orientation (normal and thumb), consecutive ones (from where the palm was held) at most
    MAX_STEP_DEG apart; 1-2 end palm down and 3-4 palm up, exactly, in the world."""
    task, field_plan, _ = orientation_plan
    assert [s.id for s in field_plan.subtasks] == list(range(1, 15)) and field_plan.not_applicable == []
    held = dict(field_plan.hold_turn_W)
    for sub in field_plan.subtasks:
        for track in sub.tracks():
            previous = held[track.hand]
            for target in track.palm_targets_W:
                assert target is not None and target.thumb_W is not None
                angle = math.degrees(angle_axis(_target_R(target) @ _target_R(previous).T)[1])
                assert angle <= MAX_STEP_DEG + 1.0, (sub.id, track.hand, angle)
                previous = target
            held[track.hand] = previous
    for k, word in ((1, [0, 0, -1]), (2, [0, 0, -1]), (3, [0, 0, 1]), (4, [0, 0, 1])):
        np.testing.assert_allclose(field_plan.subtasks[k - 1].palm_targets_W[-1].normal_W, word, atol=1e-12)


def test_paper_mode_plans_no_orientation_and_leaves_the_palm_turns_out():
    _, adonis = make_adonis_diagram()
    task = load_task(IK_DANCE)
    paper = dataclasses.replace(ORIENTATION, orientation_fields=False)
    assert not any(cp.has_palm_target() for s in control_points(paper, adonis, task).subtasks for cp in s.points)
    field_plan = plan(paper, adonis, task)
    assert field_plan.not_applicable == [3, 4]
    assert all(t is None for s in field_plan.subtasks for t in s.palm_targets_W)
    assert ForceFieldConfig().servo_gains_in_force() == ForceFieldConfig().servo_gains


def test_orientation_mode_releases_the_forearm_rotation_alone():
    config = ORIENTATION
    gains = config.servo_gains_in_force()
    assert gains.type_kp["wrist_pronation"] == 0.0
    assert gains.type_kd["wrist_pronation"] == config.released_wrist_damping * config.servo_gains.type_kd[
        "wrist_pronation"]
    for name in ("wrist_flexion", "wrist_deviation", "shoulder_rotation", "waist_flexion", "neck_rotation"):
        assert gains.type_kp[name] == config.servo_gains.type_kp[name] > 0


# ----- the rotational bases in the sequencer -----

@pytest.mark.oracle
@pytest.mark.parametrize("combination", ["vector_sum", "winner_take_all"])
def test_the_sequencer_hands_over_the_palms_turn_like_its_position(orientation_plan, combination):
    """During a hand-over (weight w by smoothstep over blend_s) the moving palm's torque is the
    weighted sum of the previous and the current rotational basis (or the heavier one alone), each
    c_r (a g(theta) - w) with its own Theta; the resting palm is held toward where it was turned."""
    task, field_plan, _ = orientation_plan
    config = dataclasses.replace(ORIENTATION, combination=combination)
    sequencer = Sequencer(field_plan, config, np.zeros(NUM_DOF))
    rng = np.random.default_rng(3)

    def random_R() -> np.ndarray:
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        w, x, y, z = q
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])

    still = np.zeros((2, 3))
    p_W = rng.normal(0.0, 0.3, (2, 3)) + [0, 0, 1.2]
    R_switch = np.array([random_R(), random_R()])
    k = 4  # subtask 5, its second point: the previous basis is the first point's
    sub = field_plan.subtasks[k]
    state = dataclasses.replace(sequencer.initial_state(), started=True)
    seen = HandsSeen(p_W=p_W, v_W=still, e_W=p_W, ve_W=still, R_WP=R_switch, w_WP=still)
    state = sequencer._switch(state, k, 0, 10.0, seen)
    state = sequencer._switch(state, k, 1, 11.0, seen)
    Theta_previous = angle_axis(_target_R(sub.palm_targets_W[0]) @ R_switch[0].T)[1]
    Theta = angle_axis(_target_R(sub.palm_targets_W[1]) @ R_switch[0].T)[1]

    t = 11.0 + 0.3 * config.blend_s
    R_now, w_now = np.array([random_R(), random_R()]), rng.normal(0.0, 1.0, (2, 3))
    torques = sequencer.forces_and_eps(state, t, HandsSeen(p_W=p_W, v_W=still, e_W=p_W, ve_W=still, R_WP=R_now,
                                                           w_WP=w_now)).palm_torques_W
    u = 0.3
    w = u * u * (3 - 2 * u)
    previous = _torque(R_now[0], w_now[0], sub.palm_targets_W[0], Theta_previous, config)
    current = _torque(R_now[0], w_now[0], sub.palm_targets_W[1], Theta, config)
    expected = (1 - w) * previous + w * current if combination == "vector_sum" else (current if w >= 0.5 else previous)
    np.testing.assert_allclose(torques[0], expected, rtol=2e-3, atol=1e-9)
    # The left palm has not moved yet: held toward its start orientation, a linear basis (Theta 0).
    held = field_plan.hold_turn_W["left"]
    axis, angle = angle_axis(_target_R(held) @ R_now[1].T)
    linear = config.turn_gain_N_m_s_rad * (axis * config.turn_final_gain_per_s * angle - w_now[1])
    np.testing.assert_allclose(torques[1], linear, rtol=1e-6, atol=1e-9)
