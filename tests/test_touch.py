"""Touch as a goal: a !Reach that names a body to touch is planned onto that body's surface, the
hand pressed a few millimetres into it, and the run makes the touch with self-contact on.

The plan is checked by SceneGraph's signed distances at its postures (an independent route through
the model's shapes); the run by the contact meter's forces and penetrations.
"""

import dataclasses

import numpy as np
import pandas as pd
import pytest
from goldens import assert_matches_golden
from oracles import body_pair_distances

from adonis_drake.app.golden import golden_path, golden_table
from adonis_drake.app.reproduce import check_same_subtasks, touch_columns
from adonis_drake.app.runs import run_scenario
from adonis_drake.controllers.plan import shared_postures
from adonis_drake.evaluation.contact import MAX_PENETRATION_M, TOUCH_HELD_FRACTION
from adonis_drake.evaluation.goals import ClearanceMeter
from adonis_drake.model import REPO_ROOT
from adonis_drake.planning.ik_postures import PALMS_MEET_M, plan_postures
from adonis_drake.planning.key_postures import make_joint_torque_plan
from adonis_drake.planning.plan_geometry import TOUCH_PALM_TOLERANCE_M, TOUCH_PRESS_M, TOUCH_ZONE_M
from adonis_drake.reporting.figure3 import touch_claims, touch_markdown
from adonis_drake.sim.scenario import default_scenario_path, load_scenario, touch_runs, validate_scenario
from adonis_drake.tasks import TaskError, load_task

TOUCH_DANCE = REPO_ROOT / "tasks" / "macarena_touch.yaml"
# The touches of the touch Macarena: subtask -> the pairs it asks to touch.
ASKED = {5: [frozenset({"right_hand", "torso"})], 6: [frozenset({"left_hand", "torso"})],
         7: [frozenset({"right_hand", "head"})], 8: [frozenset({"left_hand", "head"})],
         9: [frozenset({"right_hand", "torso"})], 10: [frozenset({"left_hand", "torso"})],
         11: [frozenset({"right_hand", "pelvis"})], 12: [frozenset({"left_hand", "pelvis"})],
         13: [frozenset({"right_hand", "pelvis"}), frozenset({"left_hand", "pelvis"})],
         14: [frozenset({"right_hand", "left_hand"})]}
# The pairs each subtask's key posture holds in touch (an earlier step's touch held while the other hand moves).
HELD = {5: ASKED[5], 6: ASKED[5] + ASKED[6], 7: ASKED[6] + ASKED[7], 8: ASKED[7] + ASKED[8],
        9: ASKED[8] + ASKED[9], 10: ASKED[9] + ASKED[10], 11: ASKED[10] + ASKED[11], 12: ASKED[11] + ASKED[12],
        13: ASKED[13], 14: ASKED[14]}
# The controllers whose touch runs are the touch reproduction's (with golden tables).
PAPER_CONTROLLERS = ("joint_torque", "force_field")
# Where a palm touches the torso or the hips, by subtask, torso frame: the point of the surface
# nearest the dance's target (the torso's box spans x +-0.1, y +-0.15, z 0-0.38 m; the shoulder
# landmarks are at y +-0.18, z 0.385; the hips' points 1 cm in from their targets).
CONTACTS_T = {5: ("right", "torso", np.array([0.04, 0.13, 0.38])),  # left_shoulder_top + [0.04, -0.05, 0]: the top
              6: ("left", "torso", np.array([0.1, -0.15, 0.305])),  # right_shoulder_top + [0.12, 0.03, -0.08]
              9: ("right", "torso", np.array([0.1, 0.13, 0.11])),  # left_ribs + [0.01, 0, -0.06]
              10: ("left", "torso", np.array([0.1, -0.13, 0.24])),  # right_ribs + [0.01, 0, 0.07]
              11: ("right", "pelvis", np.array([0.0, -0.16, -0.06])),
              12: ("left", "pelvis", np.array([0.0, 0.16, -0.06]))}


@pytest.fixture(scope="module")
def planned():
    task = load_task(TOUCH_DANCE)
    return task, shared_postures(task, TOUCH_DANCE)  # the shipped plan


def test_a_touch_is_planned_pressed_into_its_body_and_clear_of_everything_else(planned):
    task, postures = planned
    meter = ClearanceMeter()
    for k, held in HELD.items():
        pairs = body_pair_distances(meter, postures.goal_posture(k))
        for bodies in held:  # the hand's nearest part TOUCH_PRESS_M (within 1 mm) into what it touches
            assert -(TOUCH_PRESS_M + 1e-3) - 1e-6 <= pairs[bodies] <= -(TOUCH_PRESS_M - 1e-3) + 1e-6, (k, bodies)
        # Every other pair apart (the hip's thighs are the pelvis's shapes: its pair is the touch's).
        assert min(d for bodies, d in pairs.items() if bodies not in held) >= 0.0, k
    # The palm centre near the point of the ribs' or the hip's surface nearest the target.
    plant = meter.adonis.plant
    for k, (hand, _, contact) in CONTACTS_T.items():
        plant.SetPositions(meter._plant_context, postures.goal_posture(k))
        p_TP = meter.adonis.palm_frame(hand).CalcPose(meter._plant_context, meter.adonis.torso_frame()).translation()
        assert np.linalg.norm(p_TP - contact) <= TOUCH_PALM_TOLERANCE_M + 1e-6, k
    # The clap: palm on palm, the centres within the planner's PALMS_MEET_M (4 mm; the issue asks for 1 cm).
    plant.SetPositions(meter._plant_context, postures.goal_posture(14))
    palms = [meter.adonis.palm_frame(h).CalcPoseInWorld(meter._plant_context).translation() for h in ("right", "left")]
    assert np.linalg.norm(palms[0] - palms[1]) <= PALMS_MEET_M + 1e-6


def test_the_way_to_a_touch_meets_its_body_only_near_the_contact(planned):
    """Along the plan's reaches a touching pair comes within 4 mm only with the palm near where it
    touches, and no deeper than the press allows; no other pair meets."""
    task, postures = planned
    plan = make_joint_torque_plan(task, postures, time_scaling="minimum_jerk")
    meter = ClearanceMeter()
    torso = meter.adonis.torso_frame()
    trajectory = plan.trajectory()
    # Subtasks 11, 12 and 14, the left hand on the ribs through 11 (13's hip circles are IK samples,
    # checked at the samples, not between).
    times = np.concatenate([np.linspace(plan.timings[k].start_s, plan.timings[k].end_s, 120) for k in (10, 11, 13)])
    # The touches in force there: the palms on the ribs (9, 10) and on the hips (11, 12).
    contacts = {frozenset({f"{hand}_hand", body}): p for k, (hand, body, p) in CONTACTS_T.items()
                if k in (9, 10, 11, 12)}
    for t in times:
        q = trajectory.value(t).ravel()
        pairs = body_pair_distances(meter, q)
        meter.adonis.plant.SetPositions(meter._plant_context, q)
        palms = {h: meter.adonis.palm_frame(h).CalcPose(meter._plant_context, torso).translation()
                 for h in ("right", "left")}
        for bodies, d in pairs.items():
            if d >= 0.004:
                continue
            assert bodies in {b for pairs_ in ASKED.values() for b in pairs_}, (t, bodies, d)
            assert d >= -(TOUCH_PRESS_M + 2e-3), (t, bodies, d)
            if bodies in contacts:  # on the ribs or the hip: near the contact point
                hand = next(h for h in palms if f"{h}_hand" in bodies)
                assert np.linalg.norm(palms[hand] - contacts[bodies]) <= TOUCH_ZONE_M + 1e-6, (t, bodies)
            else:  # the clap: the palms near each other
                assert np.linalg.norm(palms["right"] - palms["left"]) <= 2 * TOUCH_ZONE_M, (t, bodies)


def test_a_hand_goes_from_one_touch_to_the_next_the_short_way(planned):
    """From the head to the ribs (10), from the ribs to the hip out from under the other forearm
    (11) and from the ribs to the hip (12) the palm travels less than three times the straight
    distance between its touches (by the plant's forward kinematics along the plan's trajectory);
    the path search's detours swept it 1.6-1.8 m, 3.8-5.2 times that, over the head and out to
    the side."""
    task, postures = planned
    plan = make_joint_torque_plan(task, postures, time_scaling="minimum_jerk")
    meter = ClearanceMeter()
    trajectory = plan.trajectory()
    for k, hand in ((10, "left"), (11, "right"), (12, "left")):
        timing = plan.timings[k - 1]
        palms = []
        for t in np.linspace(timing.start_s, timing.end_s, 400):
            meter.adonis.plant.SetPositions(meter._plant_context, trajectory.value(t).ravel())
            palms.append(meter.adonis.palm_frame(hand).CalcPoseInWorld(meter._plant_context).translation())
        travel = float(np.sum(np.linalg.norm(np.diff(palms, axis=0), axis=1)))
        assert travel < 3.0 * np.linalg.norm(palms[-1] - palms[0]), (k, travel)


def test_the_force_fields_goal_of_a_touch_is_the_planned_palm_pressed_on_the_body(planned):
    """The field's last EP of a touching step is the palm of the plan's goal posture (by the plant's
    own forward kinematics), the hand pressed into what it touches, not the dance's target (up to
    3 cm off the surface); a step that touches nothing keeps the dance's target."""
    from adonis_drake.model import make_adonis_diagram
    from adonis_drake.planning.field_control_points import control_points_from_postures
    from adonis_drake.planning.field_plan import make_force_field_plan

    task, postures = planned
    _, adonis = make_adonis_diagram()
    plan = make_force_field_plan(task, control_points_from_postures(task, postures, adonis), adonis, postures=postures)
    by_id = {sub_id: sub for sub_id, sub in zip([s.id for s in task.subtasks if s.id not in plan.not_applicable],
                                                 plan.subtasks, strict=True)}
    context = adonis.plant.CreateDefaultContext()
    X_WT = adonis.torso_frame().CalcPoseInWorld(context)
    for s in task.subtasks:
        if s.id not in by_id or s.goal.kind != "cartesian" or s.oscillation is not None:
            continue
        if s.goal.touch:
            adonis.plant.SetPositions(context, postures.goal_posture(s.id))
            expected = adonis.palm_frame(s.hand).CalcPoseInWorld(context).translation()
            adonis.plant.SetPositions(context, np.zeros(adonis.plant.num_positions()))
        else:
            p_TL = adonis.landmark_frame(s.goal.landmark).CalcPose(context, adonis.torso_frame()).translation()
            expected = X_WT.multiply(p_TL + np.asarray(s.goal.offset_T_m))
        np.testing.assert_allclose(by_id[s.id].points_W[-1], expected, atol=1e-9, err_msg=str(s.id))
        assert by_id[s.id].touch_press_m == (TOUCH_PRESS_M if s.goal.touch else 0.0), s.id  # reached on the body


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["joint_torque", "force_field", "operational_space"])
def test_every_controller_makes_and_holds_the_touches_lightly(controller, tmp_path):
    """The touch Macarena under each controller (the operational space's scenario: the IK plan's
    palms, the law at 500 Hz): every touch made and held lightly, every step reached, no other pair
    in contact; the paper's two controllers match their golden tables."""
    scenario = REPO_ROOT / "scenarios" / f"touch_macarena_{controller}.yaml"
    result = run_scenario(load_scenario(scenario), scenario_path=scenario, out=tmp_path / "run")
    table = result.subtasks.set_index("subtask")
    for k in ASKED:
        row = table.loc[k]
        assert row["touch_made"] and row["touch_held_fraction"] >= TOUCH_HELD_FRACTION, row
        assert 0.3 <= row["touch_mean_N"] <= 15.0, row  # a light, steady press: a few newtons
        assert row["goal_status"] == "reached", row
    assert table.loc[14, "other_touch_made"]
    applicable = table[table["applicable"]]
    assert (applicable["max_penetration_m"] <= MAX_PENETRATION_M).all()
    assert (applicable["unasked_contact_N"] == 0.0).all()  # no pair touched that was not asked to
    assert (applicable["collision"].fillna("") == "").all()  # the touches are no collisions
    assert applicable["min_clearance_m"].min() >= 0.0
    # The clap: the palms meet flat, their centres within 1 cm (planned within 4 mm; the press slides them).
    assert table.loc[14, "palm_gap_m"] <= 0.01
    if controller in PAPER_CONTROLLERS:  # the touch reproduction's runs (make golden writes their tables)
        assert_matches_golden(golden_table(result.subtasks), golden_path(f"{controller.replace('_', '-')}-touch"))


def test_a_flat_clap_then_both_palms_to_the_hips_is_planned(tmp_path):
    """A new user's dance: the right palm on the head, the left on the hip, a clap, then both palms
    to the hips at once. From the flat clap the second hand found no posture from its own starts
    (SNOPT: "current point cannot be improved"), and the step was refused as if no posture put the
    palm there; planned one hand after the other, the second also from the arms' earlier key
    postures, both palms end pressed on the hips (SceneGraph) and every other pair apart."""
    path = tmp_path / "clap_then_hips.yaml"
    path.write_text("""name: clap_then_hips
steps:
  - {id: 1, duration_s: 1.0, do: !Reach {hand: right, landmark: head_back, offset_T_m: [0.1, 0.0, 0.1], touch: head}}
  - {id: 2, duration_s: 1.0, do: !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}}
  - id: 3
    duration_s: 1.2
    do: !Together
      parts:
        - !Reach {hand: right, landmark: sternum, offset_T_m: [0.3, 0.0, 0.05], palm_normal_T: [0, 1, 0],
                  touch: left_hand}
        - !Reach {hand: left, landmark: sternum, offset_T_m: [0.3, 0.0, 0.05], palm_normal_T: [0, -1, 0],
                  touch: right_hand}
  - id: 4
    duration_s: 1.0
    do: !Together
      parts:
        - !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}
        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}
""")
    postures = plan_postures(load_task(path), dance_path=path)
    pairs = body_pair_distances(ClearanceMeter(), postures.goal_posture(4))
    on_hips = [frozenset({"right_hand", "pelvis"}), frozenset({"left_hand", "pelvis"})]
    for bodies in on_hips:
        assert -(TOUCH_PRESS_M + 1e-3) - 1e-6 <= pairs[bodies] <= -(TOUCH_PRESS_M - 1e-3) + 1e-6, bodies
    assert min(d for bodies, d in pairs.items() if bodies not in on_hips) >= 0.0


def test_a_touch_needs_self_contact():
    scenario = load_scenario(default_scenario_path("joint-torque"))
    scenario = dataclasses.replace(scenario, dance_path=str(TOUCH_DANCE))
    with pytest.raises(TaskError, match=r"plant\.self_contact.*self_contact: true"):
        validate_scenario(scenario)


@pytest.mark.parametrize(("reach", "field", "message"), [
    ("!Reach {hand: right, landmark: right_hip, touch: right_forearm}", "touch", "cannot touch 'right_forearm'"),
    ("!Reach {hand: right, landmark: right_hip, touch: knee}", "touch", "cannot touch 'knee'"),
    ("!Reach {hand: right, landmark: sternum, offset_T_m: [0.3, 0, 0], touch: left_hand}", "palm_normal_T",
     "faces it"),
])
def test_a_touch_names_a_body_the_hand_can_touch(tmp_path, reach, field, message):
    path = tmp_path / "bad.yaml"
    path.write_text(f"name: bad\nsteps:\n  - {{id: 1, duration_s: 1.0,\n     do: {reach}}}\n")
    with pytest.raises(TaskError, match=message) as error:
        load_task(path)
    assert f".{field} (line" in error.value.field


def test_a_touch_target_far_from_the_body_is_refused_naming_the_distance(tmp_path):
    path = tmp_path / "far.yaml"
    path.write_text("name: far\nsteps:\n  - {id: 1, duration_s: 1.0,\n     do: !Reach {hand: right, "
                    "landmark: right_hip, offset_T_m: [0.0, -0.08, 0.0], touch: pelvis}}\n")
    with pytest.raises(TaskError, match=r"9\.0 cm from the pelvis's surface.*within 3 cm"):
        plan_postures(load_task(path), dance_path=path)


def test_the_touch_reproduction_runs_each_paper_controller_with_and_without_touches():
    runs = touch_runs()
    assert list(runs) == ["joint-torque", "joint-torque-touch", "force-field", "force-field-touch"]
    for label, (_, path) in runs.items():
        assert path.is_file(), path
        assert load_scenario(path).plant.self_contact == label.endswith("-touch")
    assert [c.name for c in touch_columns()] == ["torque", "torque_touch", "force", "force_touch"]


def test_figure3_compares_only_dances_with_the_same_subtasks(tmp_path):
    """The touch dance has the Macarena's subtasks (its targets and touches differ); a dance whose
    step moves the other hand is refused, naming it."""
    standard, touch = (load_scenario(REPO_ROOT / "scenarios" / name) for name in
                       ("macarena_joint_torque.yaml", "touch_macarena_joint_torque.yaml"))
    tasks = {"a": load_task(standard.dance_path), "b": load_task(touch.dance_path)}
    check_same_subtasks(tasks, {"a": standard, "b": touch})
    other = tmp_path / "other.yaml"
    step_5 = "do: !Reach {hand: right, landmark: left_shoulder_top"
    other.write_text(TOUCH_DANCE.read_text().replace(step_5, step_5.replace("right", "left", 1), 1))
    tasks["b"] = load_task(other)
    with pytest.raises(TaskError, match="other.yaml: steps: the run b dances other subtasks"):
        check_same_subtasks(tasks, {"a": standard, "b": dataclasses.replace(touch, dance_path=str(other))})


def test_the_touch_section_ranks_7_and_8_with_and_without_contact_beside_the_humans():
    """A hand-worked table: jerk ranks (1 the jerkiest) and the verdict on each subtask touching the head."""
    human = [5, 4, 1, 1, 1, 1, 9, 8, 1, 1, 1, 1]  # 7 and 8 the two jerkiest
    table = pd.DataFrame({"subtask": range(1, 13), "human_jerk": human,
                          "ours_torque_jerk": [12, 11, 10, 9, 8, 7, 1, 6, 5, 4, 3, 2],  # 7: 12th, 8: 7th
                          "ours_torque_touch_jerk": [12, 11, 10, 9, 8, 7, 100, 6, 5, 4, 3, 2]})  # 7: 1st, 8: 8th
    claims = touch_claims(table, [7])
    assert [(c.passed, c.detail) for c in claims] == [(True, "rank 1 of 12 with contact, 12 without; the human's 1 "
                                                              "of 12.")]
    text = touch_markdown(table, claims, [7])
    assert "| human | 1 | 2 | 12 |" in text
    assert "| ours torque, no contact | 12 | 7 | 12 |" in text
    assert "| ours torque, touching | 1 | 8 | 12 |" in text
    table["ours_torque_touch_jerk"] = table["ours_torque_jerk"]  # the touch changed nothing
    assert not touch_claims(table, [7])[0].passed


def test_an_oscillation_that_presses_a_touching_hand_deeper_is_refused_naming_the_press(tmp_path):
    """The right hand on the head, patting it from the wrist (+-10 deg): refused while planning,
    naming the touching pair and how deep (the touch allows its 5 mm press and 2 mm); centred
    12 deg off the head, the pat is planned."""
    def pat(oscillation: str):
        path = tmp_path / "pat.yaml"
        path.write_text(f"""name: pat
steps:
  - {{id: 1, description: Right hand on top of the head, duration_s: 1.0,
     do: !Reach {{hand: right, landmark: head_back, offset_T_m: [0.1, 0.0, 0.1], touch: head}}}}
  - {{id: 2, description: Pat the head from the wrist, duration_s: 2.0, move_on: time,
     do: !Oscillate {{{oscillation}, frequency_hz: 1.0, cycles: 2}}}}
""")
        return path

    path = pat("amplitudes_deg: {right_wrist_flexion: 10}")
    with pytest.raises(TaskError, match=r"of subtask 2 it presses head and right_hand, which touch, \d+\.\d mm into "
                                        r"each other \(at most 7 mm"):
        plan_postures(load_task(path), dance_path=path)
    path = pat("amplitudes_deg: {right_wrist_flexion: 8}, centers_deg: {right_wrist_flexion: -12}")
    plan_postures(load_task(path), dance_path=path)
