"""The main job: the three standard dances (joint torque, force field in paper mode and in
orientation mode), Figure 3 beside the paper's, the paper's claims, golden tables, playback."""

import json
import math
import shutil
import subprocess

import matplotlib.image
import numpy as np
import pandas as pd
import pytest
from goldens import assert_matches_golden

from adonis_drake.app.golden import golden_path, golden_table
from adonis_drake.app.reevaluate import evaluate_run_folder
from adonis_drake.app.reproduce import figure3_columns, reproduce
from adonis_drake.app.runs import run_scenario
from adonis_drake.controllers.registry import CONTROLLERS, PAPER_CONTROLLERS
from adonis_drake.evaluation.metrics import EVALUATION_COLUMNS
from adonis_drake.model import REPO_ROOT
from adonis_drake.reporting.figure3 import figure3_report
from adonis_drake.sim.scenario import load_scenario, paper_scenario_path, run_stem, standard_runs

RUNS = list(standard_runs())  # each controller's standard run and its variants (human, optimised, orientation)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def repro(tmp_path_factory):
    return reproduce(tmp_path_factory.mktemp("repro") / "latest", progress=False)


def test_reproduction_folder_has_every_product(repro):
    out = repro.out
    assert RUNS == ["joint-torque", "joint-torque-human", "joint-torque-optimised", "force-field",
                    "force-field-orientation", "force-field-optimised", "operational-space"]
    for name in ("figure3.csv", "figure3.md", "claims.md", "summary.txt", "ending.md", "jerk_per_subtask.png",
                 "palm_paths.png",
                 "speed_profiles.png", "joint_angles_joint_torque.png", "playback.html",
                 *(f"filmstrip_{run_stem(label)}.png" for label in RUNS)):
        assert (out / name).is_file() and (out / name).stat().st_size > 1000, name
    for folder in map(run_stem, RUNS):
        for name in ("log.parquet", "subtasks.csv", "manifest.json", "evaluation.csv"):
            assert (out / folder / name).is_file(), (folder, name)
        evaluation = pd.read_csv(out / folder / "evaluation.csv")
        assert set(EVALUATION_COLUMNS) <= set(evaluation.columns) and len(evaluation) == 14
    assert "m^2/s^5" in (out / "claims.md").read_text() and "m^2/sec^6" in (out / "figure3.md").read_text()


@pytest.mark.parametrize("label", RUNS)
def test_evaluate_of_an_untouched_run_folder_is_identical(repro, label, tmp_path):
    """Re-evaluating a folder nobody touched gives the stored tables byte for byte (the via points
    and the controller's goal points stored exactly) and says no input changed."""
    folder = tmp_path / run_stem(label)
    shutil.copytree(repro.out / run_stem(label), folder)
    result = evaluate_run_folder(folder)
    assert result.notes == ["subtasks.reevaluated.csv is identical to the stored subtasks.csv",
                            "evaluation.reevaluated.csv is identical to the stored evaluation.csv"], result.notes


def test_a_second_reproduction_keeps_the_unchanged_runs_and_simulates_the_rest_to_the_same_bits(repro, tmp_path):
    """Replacing a reproduction keeps each run nothing has changed (app.reuse) and simulates a run
    whose folder no longer holds what it wrote; the simulated run's files come out byte for byte as
    the first time (the simulation is deterministic), and so do Figure 3, the claims and the ending."""
    out = tmp_path / "latest"
    shutil.copytree(repro.out, out)
    with (out / "joint_torque" / "subtasks.csv").open("a") as table:
        table.write("\n")  # an edit by hand: the folder no longer stands for its run
    again = reproduce(out, force=True, progress=False, playback=False)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["runs_simulated"] == {"joint-torque": "its subtasks.csv is not the file the run wrote"}
    assert manifest["runs_kept"] == RUNS[1:]
    for label in RUNS:
        run = json.loads((out / run_stem(label) / "manifest.json").read_text())
        assert ("kept_from" in run) == (label != "joint-torque"), label
        for name in ("log.parquet", "subtasks.csv", "evaluation.csv"):
            assert (out / run_stem(label) / name).read_bytes() == (repro.out / run_stem(label) / name).read_bytes()
    for name in ("figure3.csv", "figure3.md", "claims.md", "ending.md"):
        assert (out / name).read_bytes() == (repro.out / name).read_bytes(), name
    pd.testing.assert_frame_equal(again.figure3, repro.figure3)


# The paper's Figure 3 as its text prints it (Matarić, Zordan & Mason 1998, Section 7.3): subtask, then
# jerk and time of the human, the torque-driven and the force-driven controller; * not performed. Typed
# here from the paper, apart from data/figure3_jerk.csv, which the report reads.
PAPER_FIGURE3 = """
1 85800 1.00 38500 0.70 1100 2.87
2 89000 1.33 63400 0.57 560 1.73
3 1970 1.33 1010 0.73 * *
4 5060 0.87 1930 0.53 * *
5 18800 0.30 55200 0.57 360 3.40
6 21200 1.00 84100 0.47 360 3.27
7 141000 1.00 105000 0.90 22600 1.60
8 111000 1.57 64000 0.70 7300 1.70
9 68200 0.90 205000 0.60 14700 1.67
10 65900 1.13 401000 0.67 3200 1.67
11 71900 0.80 8990 0.30 20 1.67
12 12100 1.00 12800 1.00 40 1.73
"""


def test_figure3_puts_the_papers_numbers_beside_ours(repro):
    """The paper's columns of figure3.csv are the paper's printed numbers (an independent typing)."""
    table = pd.read_csv(repro.out / "figure3.csv")
    rows = [[float("nan") if x == "*" else float(x) for x in line.split()]
            for line in PAPER_FIGURE3.strip().splitlines()]
    np.testing.assert_array_equal(table["subtask"].to_numpy(), [r[0] for r in rows])
    for k, column in enumerate(("human_jerk", "human_time_s", "torque_jerk", "torque_time_s", "force_jerk",
                                "force_time_s"), start=1):
        np.testing.assert_array_equal(table[column].to_numpy(), [r[k] for r in rows], err_msg=column)



@pytest.mark.oracle
def test_figure3_jerk_matches_an_independent_differentiation_of_the_logged_palm(repro):
    """Each of our Figure 3 jerk figures, recomputed here from log.parquet alone by another route: the
    third difference of the palm *positions* (the evaluator differentiates the logged velocities),
    squared and summed over the subtask times dt. Within 2%; the palm rotations (joint torque 3, 4)
    within 15%: their jerk is small and sits at the subtask's edges, which the routes sample
    differently by half a step."""
    table = pd.read_csv(repro.out / "figure3.csv").set_index("subtask")
    for folder, column in (("joint_torque", "ours_torque_jerk"), ("force_field", "ours_force_jerk"),
                           ("force_field_orientation", "ours_force_orientation_jerk"),
                           ("joint_torque_human", "ours_torque_human_jerk"),
                           ("joint_torque_optimised", "ours_torque_optimised_jerk"),
                           ("force_field_optimised", "ours_force_optimised_jerk")):
        log = pd.read_parquet(repro.out / folder / "log.parquet")
        t = log["time_s"].to_numpy()
        dt = float(np.median(np.diff(t)))
        for k, hand in zip(table.index, table["moving_hand"], strict=True):
            rows = np.flatnonzero(log["subtask"].to_numpy() == k)
            if not len(rows):
                assert np.isnan(table.loc[k, column])
                continue
            i0, i1 = rows[0], rows[-1] + 1  # the subtask's samples and the first one after it
            # Over the subtask's own samples, t[i0]..t[i1 - 1], as the evaluator integrates: a field
            # switched on at t[i1] by the next subtask steps the resting palm's acceleration there,
            # and that jerk belongs to the next subtask.
            p = log[[f"{hand}_palm_{a}" for a in "xyz"]].to_numpy()[i0 - 2:i1 + 3]
            jerk = np.diff(p, 3, axis=0) / dt**3  # at the half steps t[i0 - 2 + n] + 1.5 dt
            t_jerk = t[i0 - 2:i1 + 3][:-3] + 1.5 * dt
            inside = (t_jerk >= t[i0]) & (t_jerk <= t[i1 - 1])
            expected = float(np.sum(jerk[inside] ** 2) * dt)
            tolerance = 0.15 if folder.startswith("joint_torque") and k in (3, 4) else 0.02
            assert table.loc[k, column] == pytest.approx(expected, rel=tolerance), (folder, k)


# The paper's main findings (Section 7.3), asserted on this reproduction.
def test_claim_force_field_jerk_is_below_torque_driven_jerk_on_all_ten(repro):
    table = repro.figure3
    both = table.dropna(subset=["ours_force_jerk"])
    assert list(both.subtask) == [1, 2, 5, 6, 7, 8, 9, 10, 11, 12]
    assert (both.ours_force_jerk < both.ours_torque_jerk).all(), both[["subtask", "ours_force_jerk",
                                                                      "ours_torque_jerk"]]


def test_claim_force_field_subtasks_are_slower(repro):
    both = repro.figure3.dropna(subset=["ours_force_jerk"])
    assert (both.ours_force_time_s > both.ours_torque_time_s).all()


def test_claim_palm_rotations_are_not_applicable_to_the_force_field(repro):
    table = repro.figure3.set_index("subtask")
    assert table.loc[[3, 4], ["ours_force_jerk", "ours_force_time_s"]].isna().all().all()
    assert table.loc[[3, 4], ["ours_torque_jerk", "ours_torque_time_s"]].notna().all().all()


@pytest.mark.oracle
@pytest.mark.parametrize("label", RUNS)
def test_every_standard_dance_keeps_every_pair_of_body_parts_apart(repro, label):
    """From each standard run's log, every 5 ms: the signed distance of every pair of collision
    shapes on bodies not joined by a joint, by a SceneGraph query of our own, is >= 0 over the
    whole dance (the planner checks its trajectories; this checks the simulated body)."""
    from adonis_drake.model import JOINT_NAMES, make_adonis_diagram

    diagram, adonis = make_adonis_diagram()
    context = diagram.CreateDefaultContext()
    plant, inspector = adonis.plant, adonis.scene_graph.model_inspector()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    sg_context = adonis.scene_graph.GetMyContextFromRoot(context)
    joints = [plant.get_joint(i) for i in plant.GetJointIndices()]
    parent_of = {j.child_body().name(): j.parent_body() for j in joints}

    def shaped_parent(b) -> str:
        """The nearest body up the tree that has a shape (the waist's and neck's 3-DOF joints run
        through massless, shapeless links)."""
        b = parent_of[b.name()]
        while not plant.GetCollisionGeometriesForBody(b) and b.name() in parent_of:
            b = parent_of[b.name()]
        return b.name()

    joined = {frozenset((j.child_body().name(), shaped_parent(j.child_body()))) for j in joints}

    def body(geometry_id) -> str:
        return plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name()

    log = pd.read_parquet(repro.out / run_stem(label) / "log.parquet")
    q = log[[f"q_{n}" for n in JOINT_NAMES]].to_numpy()
    worst, where = np.inf, None
    for i in range(0, len(log), 5):
        plant.SetPositions(plant_context, q[i])
        query = adonis.scene_graph.get_query_output_port().Eval(sg_context)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.05):
            names = frozenset((body(pair.id_A), body(pair.id_B)))
            if len(names) == 2 and names not in joined and pair.distance < worst:
                worst, where = pair.distance, (float(log.time_s[i]), sorted(names))
    assert worst >= 0.0, (worst, where)


def test_both_standard_dances_reach_every_goal_they_can(repro):
    """Joint torque 14/14 with the whole goal (palm normal too where the dance names one, both hands
    and the oscillation in 13-14); the force field 12/12, subtasks 1-2 by position only (it does not
    control the palm), 3-4 not applicable."""
    torque = repro.runs["joint-torque"].subtasks
    assert len(torque) == 14 and torque["reached"].all() and (torque["goal_status"] == "reached").all()
    field = repro.runs["force-field"].subtasks.set_index("subtask")
    assert field.loc[[1, 2, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14], "reached"].all()
    assert (field.loc[[1, 2], "goal_status"] == "position reached, palm not controlled").all()
    assert (field.loc[[3, 4], "goal_status"] == "not applicable").all()


@pytest.mark.oracle
def test_claims_compare_the_controllers_fairly_against_the_bounds_of_each_move(repro):
    """claims.md's fair comparison has a row for every standard run, and its ratios read as bounds
    must: no run's jerk is below the minimum-jerk bound of the same move and time (the least any
    path from rest to rest has, Flash & Hogan 1985), by the evaluation tables themselves."""
    text = (repro.out / "claims.md").read_text()
    section = text[text.index("## A fair comparison"):]
    rows = [line for line in section.splitlines() if line.startswith("| ours")]
    assert len(rows) == len(RUNS), rows
    for label in RUNS:
        evaluation = repro.runs[label].evaluation.dropna(subset=["jerk_m2_s5"])
        assert (evaluation.jerk_m2_s5 >= evaluation.min_jerk_bound_m2_s5).all(), label


def _end_postures(folder):
    """(Adonis, a plant context, log, dance, [(subtask, q at its last logged row)]) of a run folder of
    the IK Macarena, read from its log.parquet alone."""
    from adonis_drake.model import JOINT_NAMES, make_adonis_diagram
    from adonis_drake.tasks import load_task

    _, adonis = make_adonis_diagram()
    log = pd.read_parquet(folder / "log.parquet")
    task = load_task(REPO_ROOT / "tasks" / "macarena_ik.yaml")
    ends = []
    for s in task.subtasks:
        last = np.flatnonzero(log["subtask"].to_numpy() == s.id)[-1]
        ends.append((s, log.loc[last, [f"q_{n}" for n in JOINT_NAMES]].to_numpy(dtype=float)))
    return adonis, adonis.plant.CreateDefaultContext(), log, task, ends


@pytest.mark.oracle
def test_operational_space_control_dances_all_fourteen_on_the_torque_driven_times(repro):
    """Operational-space control of the palms: every step reached by its table, on the same subtask
    times as the joint-torque run; by the log, the palm normal within 15 deg of the direction the
    dance names at the end of 1-4 and 14 (Drake's forward kinematics of the logged posture), and no
    palm more than 10 % faster than the plan it follows moves it (the minimum-jerk palm paths at the
    torque-driven times peak near 3 m/s: subtask 9 has 0.6 s for its path)."""
    table = repro.runs["operational-space"].subtasks
    assert (table["goal_status"] == "reached").all(), table[["subtask", "goal_status"]]
    torque = repro.runs["joint-torque"].subtasks
    np.testing.assert_allclose(table["duration_s"], torque["duration_s"], atol=1e-9)
    adonis, context, log, task, ends = _end_postures(repro.out / "operational_space")
    for s, q in ends:
        adonis.plant.SetPositions(context, q)
        X_WT = adonis.torso_frame().CalcPoseInWorld(context)
        for hand, goal in s.hand_goals():
            if goal.palm_normal:
                want = np.array([0.0, 0.0, -1.0 if goal.palm_normal == "down" else 1.0])
            elif goal.palm_normal_T:
                want = X_WT.rotation().matrix() @ np.asarray(goal.palm_normal_T, dtype=float)
            else:
                continue
            normal_W = adonis.palm_frame(hand).CalcPoseInWorld(context).rotation().matrix()[:, 2]
            assert math.degrees(math.acos(np.clip(normal_W @ want / np.linalg.norm(want), -1, 1))) <= 15.0, s.id
    from adonis_drake.controllers.operational_space.builder import plans
    from adonis_drake.sim.scenario import default_scenario_path

    plan, _ = plans(load_scenario(default_scenario_path("operational-space")).controller, adonis, task)
    trajectory = plan.trajectory()
    planned = {hand: 0.0 for hand in ("right", "left")}
    for t in np.arange(0.0, plan.end_s, 0.005):
        adonis.plant.SetPositionsAndVelocities(context, np.concatenate([trajectory.value(t).ravel(),
                                                                        trajectory.EvalDerivative(t, 1).ravel()]))
        for hand in planned:
            speed = np.linalg.norm(adonis.palm_frame(hand).CalcSpatialVelocityInWorld(context).translational())
            planned[hand] = max(planned[hand], speed)
    for hand in ("right", "left"):
        peak = np.linalg.norm(log[[f"{hand}_palm_v{a}" for a in "xyz"]].to_numpy(), axis=1).max()
        assert peak <= 1.1 * planned[hand], (hand, peak, planned[hand])


@pytest.mark.oracle
def test_orientation_mode_dances_all_fourteen_with_the_whole_goal(repro):
    """The force field in orientation mode: every subtask reached by its table, and by the log
    itself at each subtask's last row: palm normal within 15 deg of world down (1-2) or up (3-4)
    by Drake's forward kinematics of the logged posture, the elbow within 10 deg of straight at
    the end of 1-2, every Cartesian palm within 5 cm of its landmark target (the joint-torque goal
    check, not the field's own end points)."""
    from adonis_drake.evaluation.goals import check_goal
    from adonis_drake.model import JOINT_NAMES

    table = repro.runs["force-field-orientation"].subtasks
    assert (table["goal_status"] == "reached").all(), table[["subtask", "goal_status"]]
    adonis, context, _, _, ends = _end_postures(repro.out / "force_field_orientation")
    for s, q in ends:
        adonis.plant.SetPositions(context, q)
        if s.id <= 4:
            normal_W = adonis.palm_frame(s.hand).CalcPoseInWorld(context).rotation().matrix()[:, 2]
            want = [0.0, 0.0, -1.0] if s.goal.palm_normal == "down" else [0.0, 0.0, 1.0]
            assert math.degrees(math.acos(np.clip(normal_W @ want, -1, 1))) <= 15.0, s.id
        if s.id <= 2:
            assert abs(math.degrees(q[JOINT_NAMES.index(f"{s.hand}_elbow_flexion")])) <= 10.0, s.id
        for hand, goal in s.hand_goals():
            if goal.kind == "cartesian":
                assert check_goal(adonis, s, q, hand=hand, goal=goal).reached, (s.id, hand)


@pytest.mark.oracle
@pytest.mark.parametrize("label", RUNS)
def test_every_standard_dance_ends_with_hip_circles_and_a_clap_by_its_log(repro, label):
    """From log.parquet alone, by other routes than the evaluator's: the hip circles' waist angles cross
    their mean at the requested rate (period from the first and last crossing, within 5%) with the
    requested amplitude over the middle cycle (within 20%), the hands staying within 3 cm of where
    13 began; the clap ends with the palm centres within 5 cm, each palm having covered 95% of its
    path within 0.1 s of the other."""
    from adonis_drake.tasks import load_task

    task = load_task(REPO_ROOT / "tasks" / "macarena_ik.yaml")
    log = pd.read_parquet(repro.out / run_stem(label) / "log.parquet")
    osc = task.subtask(13).oscillation
    rows = log[log["subtask"] == 13]
    t = rows["time_s"].to_numpy() - rows["time_s"].iloc[0]
    period = 1.0 / osc.frequency_hz
    for name, amplitude_deg in osc.amplitudes_deg.items():
        x = np.degrees(rows[f"q_{name}"].to_numpy())
        middle = (t >= period) & (t <= 2 * period)  # the full-amplitude cycle between the ramps
        centre = 0.5 * (x[middle].max() + x[middle].min())
        crossings = t[np.flatnonzero(np.diff(np.sign(x - centre)) != 0)]
        crossings = crossings[(crossings > 0.5 * period) & (crossings < 2.5 * period)]
        measured = 2 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)
        assert abs(measured / period - 1) <= 0.05, (name, measured)
        assert abs(0.5 * (x[middle].max() - x[middle].min()) / amplitude_deg - 1) <= 0.20, name
    for hand in ("right", "left"):
        p = rows[[f"{hand}_palm_{a}" for a in "xyz"]].to_numpy()
        assert np.linalg.norm(p - p[0], axis=1).max() <= 0.03, hand
    clap = log[log["subtask"] == 14]
    ends, done = [], []
    for hand in ("right", "left"):
        p = clap[[f"{hand}_palm_{a}" for a in "xyz"]].to_numpy()
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        done.append(clap["time_s"].to_numpy()[np.searchsorted(arc, 0.95 * arc[-1])])
        ends.append(p[-1])
    assert np.linalg.norm(ends[0] - ends[1]) <= 0.05 and abs(done[0] - done[1]) <= 0.1, (ends, done)


@pytest.mark.parametrize("label", RUNS)
def test_the_elbows_of_every_standard_dance_end_where_a_dancer_puts_them(repro, label, elbow_rule_broken):
    """At the end of every Cartesian subtask of each standard run (the log's last row of it), the
    moving elbow obeys the believable-body rules the plan is made with."""
    from adonis_drake.model import JOINT_NAMES, make_adonis_diagram
    from adonis_drake.tasks import load_task

    _, adonis = make_adonis_diagram()
    context = adonis.plant.CreateDefaultContext()
    log = pd.read_parquet(repro.out / run_stem(label) / "log.parquet")
    task = load_task(REPO_ROOT / "tasks" / "macarena_ik.yaml")
    broken = []
    for s in task.subtasks:
        rows = np.flatnonzero(log["subtask"].to_numpy() == s.id)
        if s.goal.kind != "cartesian" or not len(rows):
            continue
        adonis.plant.SetPositions(context, log.loc[rows[-1], [f"q_{n}" for n in JOINT_NAMES]].to_numpy(dtype=float))
        broken.append(elbow_rule_broken(adonis, context, s))
    assert len(broken) == 10 and not any(broken), broken


SEARCH_SUBTASKS = list(range(1, 13))  # the searches' objective: subtasks 1-12 (the force field's: 1-2, 5-12)


@pytest.mark.parametrize("hand_tuned, optimised", [("joint-torque", "joint-torque-optimised"),
                                                   ("force-field", "force-field-optimised")])
def test_each_optimised_scenario_is_three_times_smoother_than_its_hand_tuned_one(repro, hand_tuned, optimised):
    """The search issue's target: squared jerk over the via-point bound, median over the subtasks,
    at least 3x lower than the hand-tuned scenario's, every goal still reached (clearance: the
    all-pair test above)."""
    def median_ratio(label):
        evaluation = repro.runs[label].evaluation.set_index("subtask").loc[SEARCH_SUBTASKS]
        return float(evaluation["jerk_over_via_bound"].dropna().median())
    assert median_ratio(optimised) <= median_ratio(hand_tuned) / 3.0, (median_ratio(optimised),
                                                                       median_ratio(hand_tuned))
    subtasks = repro.runs[optimised].subtasks.set_index("subtask")
    assert subtasks.loc[subtasks["applicable"], "reached"].all()


def test_the_optimised_force_field_reaches_at_a_bell_speed_within_the_papers_time(repro):
    """Its speed profile correlates >= 0.9 with the minimum-jerk bell on every subtask it performs,
    and its ten subtasks take at most 1.2x the paper's force-driven total (21.3 s)."""
    subtasks = repro.runs["force-field-optimised"].subtasks.set_index("subtask").loc[[1, 2, *range(5, 13)]]
    assert (subtasks["bell_correlation"] >= 0.9).all(), subtasks["bell_correlation"].to_dict()
    paper = pd.read_csv(REPO_ROOT / "data" / "figure3_jerk.csv")
    assert subtasks["duration_s"].sum() <= 1.2 * paper["force_time_s"].sum()


@pytest.mark.regression
@pytest.mark.parametrize("label", RUNS)
def test_jerk_matches_the_golden_table(repro, label):
    assert_matches_golden(golden_table(repro.runs[label].subtasks), golden_path(label))


@pytest.fixture(scope="module")
def paper_runs():
    """Both controllers on the paper's hand placements with the hand-made plans."""
    return {name: run_scenario(load_scenario(paper_scenario_path(name)), scenario_path=paper_scenario_path(name),
                               progress=False) for name in PAPER_CONTROLLERS}


@pytest.mark.regression
@pytest.mark.parametrize("controller", PAPER_CONTROLLERS)
def test_the_paper_scenarios_match_their_golden_tables(paper_runs, controller):
    assert_matches_golden(golden_table(paper_runs[controller].subtasks), golden_path(controller, paper=True))


def test_all_six_of_the_papers_readings_hold_on_the_paper_scenarios(paper_runs):
    """The paper's setting (its hand placements, hand-made plans, plain splines and gravity
    feedforward): every reading claims.md checks holds, as in the paper."""
    _, claims, _ = figure3_report({CONTROLLERS[n].stem: r.evaluation for n, r in paper_runs.items()},
                                  figure3_columns())
    assert len(claims) == 6 and all(c.passed for c in claims), [(c.text, c.detail) for c in claims if not c.passed]


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise AssertionError("headless Chromium is needed for the playback test: install Debian's 'chromium' "
                         "(.ci/run and make test do when run as root)")


def test_playback_renders_in_headless_chromium(repro, tmp_path):
    """The reproduction's one page with every run side by side shows bodies."""
    shot = tmp_path / "shot.png"
    subprocess.run([_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                    "--disable-background-networking", "--disable-component-update", "--disable-sync",
                    f"--user-data-dir={tmp_path / 'profile'}", "--window-size=800,600",
                    "--virtual-time-budget=8000", f"--screenshot={shot}", (repro.out / "playback.html").as_uri()],
                   check=True, capture_output=True, timeout=120)
    image = (matplotlib.image.imread(shot)[..., :3] * 255).astype(int)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    # Meshcat's empty scene is grey (r = g = b); Adonis's shirt is blue (0.20, 0.45, 0.75) and his
    # skin orange-ish, so a rendered body shows as many clearly blue and clearly warm pixels.
    blue = np.count_nonzero((b > r + 60) & (b > g + 30))
    warm = np.count_nonzero((r > b + 40) & (r > 100))
    assert blue > 300 and warm > 100, (blue, warm)
