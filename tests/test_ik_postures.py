"""Key postures planned by InverseKinematics from the dance (planning/ik_postures.py).

Oracles: Drake's forward kinematics for the palm, SceneGraph's signed distances (the evaluator's
ClearanceMeter, a separate code path from the planner's IK constraints) for clearance, and the
torso-frame geometry of the model (conftest's elbow rules) for the elbows.
"""

import copy
import math
import re

import numpy as np
import pytest
from oracles import SOLVER_ANGLE_SLACK_DEG, SOLVER_POSITION_SLACK_M, body_pair_distances
from pydrake.common.yaml import yaml_dump_typed

from adonis_drake.controllers.plan import plan_settings, shared_postures
from adonis_drake.evaluation.goals import ClearanceMeter
from adonis_drake.model import JOINT_NAMES, REPO_ROOT, make_adonis_diagram, positions_from_mapping
from adonis_drake.planning.ik_postures import cache_key
from adonis_drake.planning.key_postures import make_joint_torque_plan
from adonis_drake.sim.scenario import load_scenario, with_overrides
from adonis_drake.tasks import TaskError, load_task, load_yaml_typed
from adonis_drake.tasks.primitives import PrimitiveDance

IK_DANCE = REPO_ROOT / "tasks" / "macarena_ik.yaml"


@pytest.fixture(scope="module")
def planned():
    task = load_task(IK_DANCE)
    return task, shared_postures(task, IK_DANCE)


def _frames(q):
    diagram, adonis = make_adonis_diagram()
    context = adonis.plant.CreateDefaultContext()
    adonis.plant.SetPositions(context, q)
    return adonis, context


def test_every_cartesian_key_posture_puts_the_palm_on_its_target_facing_the_body(planned):
    task, postures = planned
    for s in task.subtasks:
        q = positions_from_mapping(postures.key_posture(s.id).joints_deg, degrees=True)
        adonis, context = _frames(q)
        torso = adonis.torso_frame()
        X_TP = adonis.palm_frame(s.hand).CalcPose(context, torso)
        if s.goal.kind == "joint_posture":  # used as given
            for name, angle in s.goal.joints_deg.items():
                assert math.degrees(q[JOINT_NAMES.index(name)]) == pytest.approx(angle, abs=1e-6)
            continue
        p_TL = adonis.landmark_frame(s.goal.landmark).CalcPose(context, torso).translation()
        target = p_TL + np.asarray(s.goal.offset_T_m)
        assert np.all(np.abs(X_TP.translation() - target) <= 0.003 + SOLVER_POSITION_SLACK_M), s.id  # the 3 mm box
        # The palm faces the body: its normal points at the goal body (the centre of the head sphere,
        # or into the torso box, or toward the pelvis and thigh), i.e. against the offset's side.
        n_T = X_TP.rotation().matrix()[:, 2]
        offset = np.asarray(s.goal.offset_T_m)
        assert float(n_T @ offset) < 0.0, f"subtask {s.id}: the palm faces away from the body"


def test_every_key_posture_and_every_planned_spline_keeps_the_body_apart(planned):
    """1 cm between every pair of bodies not joined by a joint at the Cartesian key postures, and
    no pair in contact anywhere along the planned trajectory (the minimum-jerk time scaling the plan
    is for, sampled every 5 ms)."""
    task, postures = planned
    meter = ClearanceMeter()
    for s in task.subtasks:
        q = positions_from_mapping(postures.key_posture(s.id).joints_deg, degrees=True)
        if s.goal.kind == "cartesian":
            assert meter.clearance(q)[0] >= 0.0099, (s.id, meter.clearance(q))
    plan = make_joint_torque_plan(task, postures, time_scaling="minimum_jerk")
    trajectory = plan.trajectory()
    for timing in plan.timings:
        for t in np.arange(timing.start_s, timing.end_s, 0.005):
            distance, pair = meter.clearance(trajectory.value(t).ravel())
            assert distance >= 0.0, f"subtask {timing.id} at {t:.3f} s: {pair} {distance * 100:.1f} cm"


def test_elbows_are_where_a_dancer_puts_them(planned, elbow_rule_broken):
    """Shoulder and rib touches: the elbow low (below the shoulder) and in front of the chest;
    behind the head: out to the side and above the shoulder; on the hips: out to the side, more to
    the side than behind."""
    task, postures = planned
    for s in task.subtasks:
        if s.goal.kind != "cartesian":
            continue
        adonis, context = _frames(positions_from_mapping(postures.key_posture(s.id).joints_deg, degrees=True))
        assert elbow_rule_broken(adonis, context, s) is None


def test_the_plan_is_reproducible_and_keyed_by_the_dance():
    task = load_task(IK_DANCE)
    edited = copy.deepcopy(task)
    edited.subtasks[4].goal.offset_T_m[0] += 0.03
    assert cache_key(task, plan_settings()) == cache_key(load_task(IK_DANCE), plan_settings())
    assert cache_key(edited, plan_settings()) != cache_key(task, plan_settings())
    retimed = copy.deepcopy(task)  # the plan is in fractions of each subtask's time
    retimed.subtasks[5].duration_s *= 2
    assert cache_key(retimed, plan_settings()) == cache_key(task, plan_settings())


def test_editing_a_goal_moves_the_joint_torque_run_palm_with_it(tmp_path):
    """The dance up to subtask 5 (the right hand to the left shoulder), run twice with that target
    moved 4 cm forward: the planned postures follow the dance, so the simulated palm ends near each
    target, 4 cm apart."""
    from adonis_drake.app.runs import run_scenario

    dance = load_yaml_typed(IK_DANCE, PrimitiveDance)
    dance.steps = [s for s in dance.steps if s.id <= 5]
    ends = []
    for dx in (0.0, 0.04):
        dance.steps[4].do.offset_T_m[0] = 0.12 + dx
        path = tmp_path / f"dance_{dx}.yaml"
        path.write_text(yaml_dump_typed(dance, schema=PrimitiveDance))
        scenario = with_overrides(load_scenario(REPO_ROOT / "scenarios" / "macarena_joint_torque.yaml"),
                                  dance_path=path)
        result = run_scenario(scenario)
        row = result.subtasks.iloc[4]
        assert row["reached"] and row["goal_error"] < 0.02, row
        palm = result.frame[["right_palm_x", "right_palm_y", "right_palm_z"]].to_numpy()[-1]  # world = torso axes
        ends.append(palm)
    assert ends[1][0] - ends[0][0] == pytest.approx(0.04, abs=0.01)


def test_a_goal_no_collision_free_posture_reaches_is_a_clear_error_before_simulating(tmp_path):
    """Both hands at one point on the back of the head (the paper's wording taken literally): the
    left hand's subtask fails in planning, naming the dance file, the step (place, id and line) and
    the real cause: the two bodies the nearest posture would bring too close."""
    dance = load_yaml_typed(IK_DANCE, PrimitiveDance)
    dance.steps = [s for s in dance.steps if s.id <= 8]
    for s in dance.steps:
        if s.id in (7, 8):
            s.do.offset_T_m = [-0.02, 0.0, 0.0]
    path = tmp_path / "same_place.yaml"
    path.write_text(yaml_dump_typed(dance, schema=PrimitiveDance))
    scenario = with_overrides(load_scenario(REPO_ROOT / "scenarios" / "macarena_joint_torque.yaml"),
                              dance_path=path)
    from adonis_drake.sim.scenario import validate_scenario

    with pytest.raises(TaskError) as raised:
        validate_scenario(scenario)
    message = str(raised.value)
    line = next(i + 1 for i, text in enumerate(path.read_text().splitlines()) if "id: 8" in text)
    assert str(path) in message and f"(step id 8, line {line})" in message, message
    assert re.search(r"brings \w+ vs \w+ to -?\d+\.\d cm apart, and 1 cm between every pair", message), message



def test_a_step_blocked_by_a_resting_arm_names_the_step_that_put_it_there(tmp_path):
    """The left palm held in front of the chest (step 1), then the right palm asked to the same
    place (step 2): no posture of both arms keeps the left palm there and makes room. The refusal
    names step 2 (the one that failed) and why: the left arm where step 1 (its line) put it, and it
    says to move this target or step 1's, not only "move the target" of step 2."""
    path = tmp_path / "blocked.yaml"
    path.write_text("""name: blocked
steps:
  - id: 1
    duration_s: 1.0
    do: !Reach {hand: left, landmark: sternum, offset_T_m: [0.35, 0.0, 0.0], palm_normal_T: [0, -1, 0]}
  - id: 2
    duration_s: 1.0
    do: !Reach {hand: right, landmark: sternum, offset_T_m: [0.35, 0.0, 0.0], palm_normal_T: [0, 1, 0]}
""")
    with pytest.raises(TaskError) as raised:
        shared_postures(load_task(path), path)
    message = str(raised.value)
    assert "steps[1].do (step id 2, line 6)" in message and "left_hand vs right_hand" in message, message
    assert "the left arm is where steps[0].do (step id 1, line 3) put it" in message, message
    assert "move this target or the one of steps[0].do (step id 1, line 3)" in message, message


def test_a_detour_has_room_around_the_moving_arm_beside_an_arm_resting_near_the_body():
    """A detour posture's room is sought around the whole body first; where a still arm already
    rests closer than any room (the hanging left arm is 0.5 cm from the hip), around the moving arm
    only: SceneGraph puts the moving arm the room's half or more from everything and leaves the
    still pairs as they were."""
    from adonis_drake.planning.collision_free_paths import _with_room
    from adonis_drake.planning.ik_postures import IkPlanner
    from adonis_drake.planning.plan_geometry import Settings

    planner = IkPlanner(load_task(IK_DANCE), Settings())
    q_ref = positions_from_mapping({"right_shoulder_flexion": 60.0, "right_elbow_flexion": 45.0}, degrees=True)
    meter = ClearanceMeter()
    still_distance, still_pair = meter.clearance(q_ref)
    assert still_distance < 0.5 * Settings().via_clearance_m and "left" in still_pair  # the resting arm by the hip
    assert _with_room(planner, q_ref, ["right"], exempt_still_pairs=False) is None  # no room around everything
    q = _with_room(planner, q_ref, ["right"], exempt_still_pairs=True)
    assert q is not None
    right_arm = [JOINT_NAMES.index(n) for n in JOINT_NAMES if n.startswith("right_")]
    assert np.array_equal(np.delete(q, right_arm), np.delete(q_ref, right_arm))
    right_bodies = {"right_upper_arm", "right_forearm", "right_hand"}
    still = frozenset(p for p in body_pair_distances(meter, q) if not p & right_bodies)
    assert meter.clearance(q, exempt=still)[0] >= 0.5 * Settings().via_clearance_m - 1e-4
    assert meter.clearance(q)[0] == pytest.approx(still_distance, abs=1e-9)  # the still pair as it was


def _raise_and_sway(tmp_path, amplitude_deg: float):
    path = tmp_path / f"sway_{amplitude_deg:g}.yaml"
    path.write_text(f"""name: raise_and_sway
steps:
  - {{id: 1, description: Raise the left arm above the head, duration_s: 1.2,
     do: !Reach {{hand: left, landmark: left_shoulder_top, offset_T_m: [0.05, 0.0, 0.50], palm_normal_T: [0, -1, 0]}}}}
  - {{id: 2, description: Sway the raised arm, duration_s: 3.0,
     do: !Oscillate {{amplitudes_deg: {{left_shoulder_abduction: {amplitude_deg:g}}}, frequency_hz: 1.0, cycles: 3}}}}
""")
    return path


def test_an_oscillation_that_swings_an_arm_into_the_body_is_refused_before_simulating(tmp_path):
    """The raised left arm swayed +-15 deg at the shoulder comes within 0.5 cm of the head (0.2 cm;
    +-12 deg clears it): refused while planning, naming the step, the pair and the share of the
    oscillation; swayed +-4 deg it is planned, and SceneGraph finds every sample of the sway 0.5 cm
    or more from the left arm."""
    from adonis_drake.planning.ik_postures import IkPlanner
    from adonis_drake.planning.plan_geometry import Settings

    path = _raise_and_sway(tmp_path, 15)
    with pytest.raises(TaskError, match=r"at \d+% of the oscillation of subtask 2 it brings head vs left_upper_arm to "
                                        r"-?\d+\.\d cm apart") as raised:
        IkPlanner(load_task(path), Settings(), dance_path=path).key_postures()
    assert str(path) in str(raised.value) and "(step id 2, line 5)" in str(raised.value)
    path = _raise_and_sway(tmp_path, 4)
    planner = IkPlanner(load_task(path), Settings(), dance_path=path)
    planner.key_postures()
    meter, left_arm = ClearanceMeter(), {"left_upper_arm", "left_forearm", "left_hand"}
    for _, q in planner.rhythms[1]:
        assert min(d for pair, d in body_pair_distances(meter, q).items() if pair & left_arm) >= 0.005 - 1e-3


def _touch_hips_and_circle(tmp_path, amplitude_deg: float):
    path = tmp_path / f"hip_circle_{amplitude_deg:g}.yaml"
    path.write_text(f"""name: touch_hips_and_circle
steps:
  - {{id: 1, description: Right hand on the right hip, duration_s: 1.0,
     do: !Reach {{hand: right, landmark: right_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}}}}
  - {{id: 2, description: Left hand on the left hip, duration_s: 1.0,
     do: !Reach {{hand: left, landmark: left_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}}}}
  - id: 3
    description: Circle the trunk over the hips, the hands kept on them
    duration_s: 4.0
    move_on: time
    do: !Together
      parts:
        - !Oscillate {{amplitudes_deg: {{waist_lateral_bend: {amplitude_deg:g}, waist_flexion: {amplitude_deg:g}}},
                      phases_deg: {{waist_flexion: 90}}, frequency_hz: 0.5, cycles: 2}}
        - !Reach {{hand: right, landmark: right_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}}
        - !Reach {{hand: left, landmark: left_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}}
""")
    return path


def test_hands_kept_on_the_hips_while_the_trunk_circles_may_touch_them_where_the_hips_are_now(tmp_path):
    """The hips move against the torso as the trunk circles over them (8 deg: a contact point
    moves a few centimetres in the torso frame): the hands kept on them are planned, each sample's
    hands pressed on the pelvis, every other pair 0.5 cm or more apart."""
    from adonis_drake.planning.ik_postures import IkPlanner
    from adonis_drake.planning.plan_geometry import TOUCH_PRESS_M, Settings

    path = _touch_hips_and_circle(tmp_path, 8)
    planner = IkPlanner(load_task(path), Settings(), dance_path=path)
    planner.key_postures()
    meter = ClearanceMeter()
    touches = {frozenset({"right_hand", "pelvis"}), frozenset({"left_hand", "pelvis"})}
    for _, q in planner.rhythms[2]:
        distances = body_pair_distances(meter, q)
        for touch in touches:  # pressed on the hip
            assert -TOUCH_PRESS_M - 2e-3 <= distances[touch] <= 0.0
        assert min(d for pair, d in distances.items() if pair not in touches) >= 0.005 - 1e-3


def test_a_clap_danced_again_after_the_hands_open_is_planned_where_the_first_one_was(tmp_path):
    """Clap, open the hands, clap again: the second clap's IK, started near the open hands, stalls
    (it was refused, "the palm can be there only turned 18 deg"); its last resort starts from the
    earlier key postures. Checked by Drake on the plan: the palms pressed into each other, each
    within the touch's reach of the target and within 10 deg of its named way, every other pair
    1 cm or more apart."""
    from adonis_drake.planning.ik_postures import IkPlanner
    from adonis_drake.planning.plan_geometry import TOUCH_PALM_TOLERANCE_M, TOUCH_PRESS_M, Settings

    clap = """    do: !Together
      parts:
        - !Reach {hand: right, landmark: sternum, offset_T_m: [0.35, 0.0, 0.0], palm_normal_T: [0, 1, 0],
                  touch: left_hand}
        - !Reach {hand: left, landmark: sternum, offset_T_m: [0.35, 0.0, 0.0], palm_normal_T: [0, -1, 0],
                  touch: right_hand}
"""
    path = tmp_path / "claps.yaml"
    path.write_text(f"""name: claps
steps:
  - id: 1
    description: Clap in front of the chest
    duration_s: 1.0
{clap}  - id: 2
    description: Open the hands
    duration_s: 0.6
    do: !Together
      parts:
        - !Reach {{hand: right, landmark: sternum, offset_T_m: [0.35, -0.15, 0.0], palm_normal_T: [0, 1, 0]}}
        - !Reach {{hand: left, landmark: sternum, offset_T_m: [0.35, 0.15, 0.0], palm_normal_T: [0, -1, 0]}}
  - id: 3
    description: Clap again
    duration_s: 0.6
{clap}""")
    q = IkPlanner(load_task(path), Settings(), dance_path=path).key_postures()[2]
    meter = ClearanceMeter()
    distances = body_pair_distances(meter, q)
    hands = frozenset({"right_hand", "left_hand"})
    assert -TOUCH_PRESS_M - 2e-3 <= distances[hands] <= 0.0
    assert min(d for pair, d in distances.items() if pair != hands) >= 0.01 - 1e-4
    plant, context = meter.adonis.plant, meter._plant_context
    plant.SetPositions(context, q)
    torso = plant.GetBodyByName("torso").body_frame()
    p_TS = plant.GetFrameByName("sternum").CalcPose(context, torso).translation()
    for hand, way in (("right", [0, 1, 0]), ("left", [0, -1, 0])):
        X_TP = plant.GetFrameByName(f"{hand}_palm").CalcPose(context, torso)
        assert np.linalg.norm(X_TP.translation() - (p_TS + [0.35, 0.0, 0.0])) <= (TOUCH_PALM_TOLERANCE_M
                                                                                  + SOLVER_POSITION_SLACK_M)
        assert math.degrees(math.acos(np.clip(X_TP.rotation().col(2) @ way, -1, 1))) <= 10.0 + SOLVER_ANGLE_SLACK_DEG


def test_an_oscillation_whose_centre_puts_the_hand_into_the_body_is_refused_naming_the_pair(tmp_path):
    """Both hands by the hips, the left arm raised overhead, then a right-wrist wave about 0 deg
    while the left arm holds (a new user's dance): the centre turns the wrist from its -35 deg at
    the hip into the pelvis. Refused naming that pair and the paths' 0.5 cm, not as if the held
    left palm could not keep its goal, nor judged against the depth the centre itself put it at."""
    from adonis_drake.planning.ik_postures import plan_postures

    path = tmp_path / "wave.yaml"
    path.write_text("""name: wave
steps:
  - id: 1
    description: Both hands to the hips
    duration_s: 1.0
    do: !Together
      parts:
        - !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.04, 0.0]}
        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.04, 0.0]}
  - id: 2
    description: Left arm above the head
    duration_s: 1.5
    do: !Reach {hand: left, landmark: left_shoulder_top, offset_T_m: [0.03, 0.0, 0.50], palm_normal_T: [1, 0, 0]}
  - id: 3
    description: Wave the right wrist, the left arm held overhead
    duration_s: 3.0
    move_on: time
    do: !Together
      parts:
        - !Oscillate {amplitudes_deg: {right_wrist_flexion: 10}, centers_deg: {right_wrist_flexion: 0},
                      frequency_hz: 1.0, cycles: 3}
        - !Reach {hand: left, landmark: left_shoulder_top, offset_T_m: [0.03, 0.0, 0.50], palm_normal_T: [1, 0, 0]}
""")
    with pytest.raises(TaskError, match=r"step id 3, line 14\).*of subtask 3 it brings pelvis vs right_hand to "
                                        r"-\d+\.\d cm apart \(at least 0\.5 cm required\)"):
        plan_postures(load_task(path), dance_path=path, cache_dir=None)
