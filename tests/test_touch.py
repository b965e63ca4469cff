"""Touch as a goal: a !Reach that names a body to touch is planned onto that body's surface, the
hand pressed a few millimetres into it, and the run makes the touch with self-contact on.

The plan is checked by SceneGraph's signed distances at its postures (an independent route through
the model's shapes); the run by the contact meter's forces and penetrations.
"""

import dataclasses

import numpy as np
import pytest

from adonis_drake.app.runs import run_scenario
from adonis_drake.controllers.plan import shared_postures
from adonis_drake.evaluation.contact import MAX_PENETRATION_M, TOUCH_HELD_FRACTION
from adonis_drake.evaluation.goals import ClearanceMeter
from adonis_drake.model import REPO_ROOT
from adonis_drake.planning.ik_postures import plan_postures
from adonis_drake.planning.key_postures import make_joint_torque_plan
from adonis_drake.planning.plan_geometry import TOUCH_PALM_TOLERANCE_M, TOUCH_PRESS_M, TOUCH_ZONE_M
from adonis_drake.sim.scenario import default_scenario_path, load_scenario, validate_scenario
from adonis_drake.tasks import TaskError, load_task

TOUCH_DANCE = REPO_ROOT / "tasks" / "macarena_touch.yaml"
# The touches of the touch Macarena: subtask -> the pairs it asks to touch.
ASKED = {11: [frozenset({"right_hand", "pelvis"})], 12: [frozenset({"left_hand", "pelvis"})],
         13: [frozenset({"right_hand", "pelvis"}), frozenset({"left_hand", "pelvis"})],
         14: [frozenset({"right_hand", "left_hand"})]}
# The pairs each subtask's key posture holds in touch (an earlier step's touch held while the other hand moves).
HELD = {11: ASKED[11], 12: ASKED[11] + ASKED[12], 13: ASKED[13], 14: ASKED[14]}


@pytest.fixture(scope="module")
def planned():
    task = load_task(TOUCH_DANCE)
    return task, shared_postures(task, TOUCH_DANCE)  # the shipped plan


def _pairs(meter: ClearanceMeter, q) -> dict[frozenset, float]:
    """Body pair -> signed distance (m) at posture q, every pair within 25 cm, by SceneGraph."""
    meter.adonis.plant.SetPositions(meter._plant_context, q)
    query = meter.adonis.scene_graph.get_query_output_port().Eval(meter._sg_context)
    out = {}
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.25):
        bodies = meter._bodies((pair.id_A, pair.id_B))
        out[bodies] = min(out.get(bodies, np.inf), pair.distance)
    return out


def test_a_touch_is_planned_pressed_into_its_body_and_clear_of_everything_else(planned):
    task, postures = planned
    meter = ClearanceMeter()
    for k, held in HELD.items():
        pairs = _pairs(meter, postures.goal_posture(k))
        for bodies in held:  # the hand's nearest part TOUCH_PRESS_M (within 1 mm) into what it touches
            assert -(TOUCH_PRESS_M + 1e-3) - 1e-6 <= pairs[bodies] <= -(TOUCH_PRESS_M - 1e-3) + 1e-6, (k, bodies)
        # Every other pair apart (the hip's thighs are the pelvis's shapes: its pair is the touch's).
        assert min(d for bodies, d in pairs.items() if bodies not in held) >= 0.0, k
    # The palm centre near the point of the hip's surface nearest the target (1 cm out from the hip).
    plant = meter.adonis.plant
    plant.SetPositions(meter._plant_context, postures.goal_posture(11))
    p_TP = meter.adonis.palm_frame("right").CalcPose(meter._plant_context, meter.adonis.torso_frame()).translation()
    assert np.linalg.norm(p_TP - np.array([0.0, -0.16, -0.06])) <= TOUCH_PALM_TOLERANCE_M + 1e-6


def test_the_way_to_a_touch_meets_its_body_only_near_the_contact(planned):
    """Along the plan's reaches a touching pair comes within 4 mm only with the palm near where it
    touches, and no deeper than the press allows; no other pair meets."""
    task, postures = planned
    plan = make_joint_torque_plan(task, postures, time_scaling="minimum_jerk")
    meter = ClearanceMeter()
    torso = meter.adonis.torso_frame()
    contacts = {"right": np.array([0.0, -0.16, -0.06]), "left": np.array([0.0, 0.16, -0.06])}
    trajectory = plan.trajectory()
    # Subtasks 11, 12 and 14 (13's hip circles are IK samples, checked at the samples, not between).
    times = np.concatenate([np.linspace(plan.timings[k].start_s, plan.timings[k].end_s, 120) for k in (10, 11, 13)])
    for t in times:
        q = trajectory.value(t).ravel()
        pairs = _pairs(meter, q)
        meter.adonis.plant.SetPositions(meter._plant_context, q)
        palms = {h: meter.adonis.palm_frame(h).CalcPose(meter._plant_context, torso).translation() for h in contacts}
        for bodies, d in pairs.items():
            if d >= 0.004:
                continue
            hands = [h for h in contacts if f"{h}_hand" in bodies]
            assert bodies in {b for pairs_ in ASKED.values() for b in pairs_}, (t, bodies, d)
            assert d >= -(TOUCH_PRESS_M + 2e-3), (t, bodies, d)
            if "pelvis" in bodies:  # on the hip: near the contact point
                assert np.linalg.norm(palms[hands[0]] - contacts[hands[0]]) <= TOUCH_ZONE_M + 1e-6, (t, bodies)
            else:  # the clap: the palms near each other
                assert np.linalg.norm(palms["right"] - palms["left"]) <= 2 * TOUCH_ZONE_M, (t, bodies)


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["joint_torque", "force_field"])
def test_both_controllers_make_and_hold_the_touches_lightly(controller, tmp_path):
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
    # The clap: the palms meet, their centres within the planner's palm tolerance of the contact point
    # each (3 cm): 3.9-4.5 cm apart, the hands touching at an angle (docs/touch.md: a flat clap is
    # still to do).
    assert table.loc[14, "palm_gap_m"] <= 2 * TOUCH_PALM_TOLERANCE_M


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
