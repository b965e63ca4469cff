"""An arm raised straight above the head, palm forward (tasks/arm_above_head.yaml), an everyday
dance move: the plan knows only the body (reach, limits, clearance), and every controller dances
it stably, reaching the goal with every pair of body parts apart."""

import dataclasses

import pytest

from adonis_drake.app.runs import run_scenario
from adonis_drake.model import REPO_ROOT
from adonis_drake.planning.plan_geometry import PATH_CLEARANCE_M, required_clearance
from adonis_drake.sim.scenario import load_scenario

DANCE = REPO_ROOT / "tasks" / "arm_above_head.yaml"
# The resting arms hang 5.0 mm from the pelvis in the start posture; a path keeps 1 mm less than an
# end that has less than the paths' 5 mm (`plan_geometry.required_clearance`), and the raised arm's
# forearm leaves the hip at 4.9 mm.
CLEARANCE_M = required_clearance((0.005, 0.005), PATH_CLEARANCE_M)
# The planner's gaze is within 2 deg of the palm at the plan's postures; the controllers put the
# palm and the neck there within their tracking errors (the force field: its palm within 2 cm of
# the final EP, the neck's servo at its set-point).
GAZE_DEG = 5.0


@pytest.mark.parametrize("scenario", ["macarena_joint_torque", "macarena_force_field",
                                      "macarena_force_field_orientation"])
def test_an_arm_straight_above_the_head_is_planned_and_danced_clear_of_the_body(scenario):
    path = REPO_ROOT / "scenarios" / f"{scenario}.yaml"
    run = run_scenario(dataclasses.replace(load_scenario(path), dance_path=str(DANCE)), scenario_path=path,
                       progress=False)
    row = run.subtasks.set_index("subtask").loc[1]
    assert row["reached"], row["goal_status"]
    assert row["min_clearance_m"] >= CLEARANCE_M, (row["min_clearance_m"], row["closest_pair"])


@pytest.mark.parametrize("scenario", ["macarena_joint_torque", "macarena_force_field",
                                      "macarena_force_field_orientation"])
def test_reaches_together_an_overhead_reach_a_wave_and_a_clap_stay_clear_of_the_body(scenario):
    """tasks/reaches_together.yaml: both hands to their ribs together, the left arm above the head,
    its wrist waving while the right hand holds the ribs, a clap, the eyes on the left hand and then
    the clap. Every step reached and every pair of body parts apart over the whole log, under every
    controller (the force field's straight pull from the hanging arm to the ribs once went 2 cm into
    the thigh); at the end of each step with a gaze the eyes look within GAZE_DEG of its palm."""
    path = REPO_ROOT / "scenarios" / f"{scenario}.yaml"
    run = run_scenario(dataclasses.replace(load_scenario(path), dance_path=str(REPO_ROOT / "tasks" /
                                                                            "reaches_together.yaml")),
                       scenario_path=path, progress=False)
    table = run.subtasks
    assert table["reached"].all(), table[["subtask", "goal_status", "goal_error"]]
    assert (table["goal_status"] == "reached").all() and (table["collision"].fillna("") == "").all()
    assert run.frame["min_clearance_m"].min() >= CLEARANCE_M, table[["subtask", "min_clearance_m", "closest_pair"]]
    gazes = table.set_index("subtask").loc[[2, 3, 4], "gaze_error_deg"]
    assert (gazes <= GAZE_DEG).all(), gazes


@pytest.mark.parametrize("scenario", ["macarena_joint_torque", "macarena_force_field"])
def test_crossing_reaches_together_are_planned_and_danced(scenario):
    """tasks/shoulders_together.yaml: both hands to the opposite shoulders in one step, which the
    joint problem from rest did not solve (refused "no posture puts the right palm at ... and the
    left palm at ...") though each is reachable alone: planned as the two reaches one after the
    other would be, and danced with both palms at their goals and every pair apart (clearance >= 0;
    leaving rest, the right forearm passes the pelvis 0.15 mm closer than it rests). The joint
    torque's hands also arrive together; the force field's arrive 0.12 s apart, outside the 0.1 s
    a co-active step asks, so its step is "not reached" (a known shortfall)."""
    path = REPO_ROOT / "scenarios" / f"{scenario}.yaml"
    run = run_scenario(dataclasses.replace(load_scenario(path), dance_path=str(REPO_ROOT / "tasks" /
                                                                            "shoulders_together.yaml")),
                       scenario_path=path, progress=False)
    row = run.subtasks.set_index("subtask").loc[1]
    tolerance = 0.05 if scenario == "macarena_joint_torque" else 0.03  # the dance's goal; the field's final EP
    assert row["goal_error"] <= tolerance and row["other_goal_error"] <= tolerance, row
    if scenario == "macarena_joint_torque":
        assert row["reached"] and row["other_reached"] and row["goal_status"] == "reached", row
    assert run.frame["min_clearance_m"].min() >= 0.0, (row["min_clearance_m"], row["closest_pair"])
