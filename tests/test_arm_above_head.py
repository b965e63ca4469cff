"""An arm raised straight above the head, palm forward (tasks/arm_above_head.yaml), an everyday
dance move: the plan knows only the body (reach, limits, clearance), and every controller dances
it stably, reaching the goal with every pair of body parts apart."""

import dataclasses

import pytest

from adonis_drake.app.runs import run_scenario
from adonis_drake.model import REPO_ROOT
from adonis_drake.sim.scenario import load_scenario

DANCE = REPO_ROOT / "tasks" / "arm_above_head.yaml"
# The resting arms hang 5.0 mm from the pelvis in the start posture (the plan's clearance there);
# the trunk's servos settle it by about a micrometre.
CLEARANCE_M = 0.005 - 2e-6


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
def test_reaches_together_an_overhead_reach_and_a_wave_stay_clear_of_the_body(scenario):
    """tasks/reaches_together.yaml: both hands to their ribs together, the left arm above the head,
    its wrist waving while the right hand holds the ribs. Every step reached and every pair of
    body parts apart over the whole log, under every controller (the force field's straight pull
    from the hanging arm to the ribs once went 2 cm into the thigh)."""
    path = REPO_ROOT / "scenarios" / f"{scenario}.yaml"
    run = run_scenario(dataclasses.replace(load_scenario(path), dance_path=str(REPO_ROOT / "tasks" /
                                                                            "reaches_together.yaml")),
                       scenario_path=path, progress=False)
    table = run.subtasks
    assert table["reached"].all(), table[["subtask", "goal_status", "goal_error"]]
    assert (table["goal_status"] == "reached").all() and (table["collision"].fillna("") == "").all()
    assert run.frame["min_clearance_m"].min() >= CLEARANCE_M, table[["subtask", "min_clearance_m", "closest_pair"]]
