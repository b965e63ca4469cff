"""The whole Macarena under joint-space PD torque control: reached goals, clearance, run folder."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from adonis_drake.app.runs import run_macarena
from adonis_drake.controllers.joint_torque import JointTorqueConfig
from adonis_drake.model import JOINT_NAMES, MOVING_BODY_NAMES, TRUNK_BODY_NAMES, make_adonis_diagram
from adonis_drake.planning.key_postures import load_joint_torque_postures, make_joint_torque_plan
from adonis_drake.sim.diagrams import make_macarena_diagram
from adonis_drake.sim.scenario import scenario_for
from adonis_drake.tasks import TaskError, load_task

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("joint_torque")
    run_macarena("joint-torque", out=out, force=True, progress=False)
    return out


@pytest.fixture(scope="module")
def kin():
    diagram, adonis = make_adonis_diagram()
    return diagram, adonis, diagram.CreateDefaultContext()


def _q(log, i):
    return log.loc[i, [f"q_{n}" for n in JOINT_NAMES]].to_numpy(dtype=float)


def test_run_folder_has_the_documented_files_and_columns(run_folder):
    log = pd.read_parquet(run_folder / "log.parquet")
    expected = (["time_s", "subtask"] + [f"q_{n}" for n in JOINT_NAMES] + [f"v_{n}" for n in JOINT_NAMES]
                + [f"{h}_palm_{a}" for h in ("right", "left") for a in "xyz"])
    assert set(expected) <= set(log.columns)
    np.testing.assert_allclose(np.diff(log["time_s"]), 1e-3, atol=1e-9)  # one row per 1 ms step
    assert log["subtask"].iloc[0] == 0 and set(log["subtask"]) == set(range(13))
    table = pd.read_csv(run_folder / "subtasks.csv")
    assert list(table.columns[:8]) == ["subtask", "hand", "start_s", "end_s", "duration_s", "jerk_m2_s5",
                                       "reached", "goal_error"]
    assert list(table["subtask"]) == list(range(1, 13))
    assert np.all(np.isfinite(table["jerk_m2_s5"])) and np.all(table["jerk_m2_s5"] > 0)
    task = load_task()
    np.testing.assert_allclose(table["duration_s"], [s.duration_s for s in task.subtasks], atol=1.5e-3)
    manifest = json.loads((run_folder / "manifest.json").read_text())
    assert {"python", "drake", "numpy"} <= set(manifest["versions"]) and manifest["config"]["gains"]
    assert manifest["versions"]["drake"].startswith("1.51")  # pyproject.toml pins drake~=1.51
    assert "real-time factor" in (run_folder / "summary.txt").read_text()


def test_every_subtask_is_reached(run_folder, kin):
    _, adonis, context = kin
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    log = pd.read_parquet(run_folder / "log.parquet")
    table = pd.read_csv(run_folder / "subtasks.csv")
    assert table["reached"].all()
    task = load_task()
    for row in table.itertuples():
        s = task.subtask(row.subtask)
        i = int(np.argmin(np.abs(log["time_s"].to_numpy() - row.end_s)))
        q = _q(log, i)
        adonis.plant.SetPositions(plant_context, q)
        X_WP = adonis.palm_frame(s.hand).CalcPoseInWorld(plant_context)
        if s.goal.kind == "joint_posture":
            for name, angle in s.goal.joints_deg.items():
                assert abs(math.degrees(q[JOINT_NAMES.index(name)]) - angle) < 5.0, (s.id, name)
            normal = X_WP.rotation().matrix()[:, 2]
            want = np.array([0, 0, -1.0 if s.goal.palm_normal == "down" else 1.0])
            assert math.degrees(math.acos(np.clip(normal @ want, -1, 1))) < 15.0, s.id
        else:
            p_WL = adonis.landmark_frame(s.goal.landmark).CalcPoseInWorld(plant_context).translation()
            assert np.linalg.norm(X_WP.translation() - p_WL) < 0.05, s.id


def test_no_hand_or_forearm_passes_through_head_or_torso_and_the_clearance_column_is_the_all_pair_minimum(
        run_folder, kin):
    """The hand/forearm-trunk pairs stay apart (the via postures' job); and the logged clearance is,
    at every sampled row, the minimum over every pair the model does not filter (all pairs but those
    joined by a joint), recomputed here by a pairwise query of our own."""
    _, adonis, context = kin
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    sg_context = adonis.scene_graph.GetMyContextFromRoot(context)
    inspector = adonis.scene_graph.model_inspector()
    log = pd.read_parquet(run_folder / "log.parquet")
    adjacent = {frozenset(("pelvis", "torso")), frozenset(("torso", "head"))}
    for side in ("right", "left"):
        adjacent |= {frozenset(("torso", f"{side}_upper_arm")), frozenset((f"{side}_upper_arm", f"{side}_forearm")),
                     frozenset((f"{side}_forearm", f"{side}_hand"))}

    def body(geometry_id) -> str:
        return adonis.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry_id)).name()

    worst_trunk = np.inf
    for i in range(0, len(log), 10):  # every 10 ms, rows the meter also evaluates (its stride is 5)
        adonis.plant.SetPositions(plant_context, _q(log, i))
        query = adonis.scene_graph.get_query_output_port().Eval(sg_context)
        all_pairs = np.inf
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(max_distance=1.0):
            names = {body(pair.id_A), body(pair.id_B)}
            assert frozenset(names) not in adjacent, names  # the model filters exactly the joined pairs
            all_pairs = min(all_pairs, pair.distance)
            if names & set(MOVING_BODY_NAMES) and names & set(TRUNK_BODY_NAMES):
                worst_trunk = min(worst_trunk, pair.distance)
        assert log["min_clearance_m"][i] == pytest.approx(min(all_pairs, 0.25), abs=1e-9), i
    assert worst_trunk > -0.01


def test_diagram_names_its_systems_and_runs_only_cpp_systems():
    handles = make_macarena_diagram(scenario_for("joint-torque"))
    diagram = handles.diagram
    assert diagram.get_name() == "joint_torque_macarena"
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {"adonis_plant", "scene_graph", "desired_posture", "planned_gravity", "joint_pd", "subtask_schedule",
            "state_logger", "subtask_logger"} <= names
    pd_inside = {s.get_name() for s in diagram.GetSubsystemByName("joint_pd").GetSystems()}
    assert "gravity_compensation" not in pd_inside
    measured = make_macarena_diagram(scenario_for("joint-torque", JointTorqueConfig(gravity_compensation="measured")))
    measured_pd = measured.diagram.GetSubsystemByName("joint_pd")
    assert "gravity_compensation" in {s.get_name() for s in measured_pd.GetSystems()}
    assert "planned_gravity" not in {s.get_name() for s in measured.diagram.GetSystems()}
    # No Python system on the per-step path: every system is a bound C++ class.
    for system in [*diagram.GetSystems(), *diagram.GetSubsystemByName("joint_pd").GetSystems()]:
        assert type(system).__module__.startswith("pydrake."), (system.get_name(), type(system))


def _assert_servo_damping_is_in_the_plant(plant, plant_context, model_plant, kd):
    """The run's plant damps each joint by the model's own damping plus the servo's kd."""
    own = np.concatenate([model_plant.GetJointByName(n).default_damping_vector() for n in JOINT_NAMES])
    run = np.concatenate([plant.GetJointByName(n).GetDampingVector(plant_context) for n in JOINT_NAMES])
    np.testing.assert_allclose(run, own + kd, rtol=0, atol=1e-12)


@pytest.mark.oracle
@pytest.mark.parametrize("mode", ["planned", "measured", "none"])
def test_commanded_torque_is_the_pd_law_at_every_step(mode):
    """At every 1 ms step and a random state, the servo's torque Kp (q_d - q) + Kd (v_d - v) + g is
    what the diagram sends to the plant plus the plant's damping beyond the model's own (-Kd v,
    integrated implicitly), computed here from the plan's q_d(t) and a plant of our own (g = the
    gravity torque at q_d, at q, or zero)."""
    config = JointTorqueConfig(gravity_compensation=mode)
    handles = make_macarena_diagram(scenario_for("joint-torque", config))
    diagram, plant = handles.diagram, handles.adonis.plant
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    actuation = plant.get_actuation_input_port()
    _, model = make_adonis_diagram()
    q_d = make_joint_torque_plan(load_task(), load_joint_torque_postures()).trajectory()
    v_d = q_d.MakeDerivative(1)
    kp, kd = config.gains.vectors()
    own = model.plant.CreateDefaultContext()
    _assert_servo_damping_is_in_the_plant(plant, plant_context, model.plant, kd)
    rng = np.random.default_rng(3)
    worst = 0.0
    step = 1 if mode == "planned" else 97  # every step for the spline; a sample of steps otherwise
    for k in range(0, round(handles.duration_s / 1e-3) + 1, step):
        t = k * 1e-3
        q, v = q_d.value(t)[:, 0] + rng.normal(0, 0.05, 20), v_d.value(t)[:, 0] + rng.normal(0, 0.5, 20)
        context.SetTime(t)
        plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
        model.plant.SetPositions(own, q_d.value(t)[:, 0] if mode == "planned" else q)
        g = -model.plant.CalcGravityGeneralizedForces(own) if mode != "none" else np.zeros(20)
        expected = kp * (q_d.value(t)[:, 0] - q) + kd * (v_d.value(t)[:, 0] - v) + g
        worst = max(worst, float(np.max(np.abs(actuation.Eval(plant_context) - kd * v - expected))))
    assert worst < 1e-3, worst  # N m; the waist carries ~30 N m against gravity


@pytest.mark.oracle
def test_planned_dynamics_feeds_the_inverse_dynamics_of_the_plan():
    """`planned_dynamics`: at every 1 ms step and a random state, the torque sent to the plant is
    Kp (q_d - q) + Kd (v_d - v) + M(q_d) a_d + C(q_d, v_d) v_d - g(q_d) + D v_d, computed here
    from the plan's spline and the mass matrix, bias term, gravity and joint damping of a plant of
    our own (the diagram uses Drake's inverse dynamics)."""
    config = JointTorqueConfig(gravity_compensation="planned_dynamics", time_scaling="minimum_jerk")
    handles = make_macarena_diagram(scenario_for("joint-torque", config))
    assert "planned_dynamics" in {s.get_name() for s in handles.diagram.GetSystems()}
    context = handles.diagram.CreateDefaultContext()
    plant = handles.adonis.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    _, model = make_adonis_diagram()
    own = model.plant.CreateDefaultContext()
    damping = np.concatenate([model.plant.GetJointByName(n).default_damping_vector() for n in JOINT_NAMES])
    q_d = make_joint_torque_plan(load_task(), load_joint_torque_postures(), time_scaling="minimum_jerk").trajectory()
    v_d, a_d = q_d.MakeDerivative(1), q_d.MakeDerivative(2)
    kp, kd = config.gains.vectors()
    _assert_servo_damping_is_in_the_plant(plant, plant_context, model.plant, kd)
    rng = np.random.default_rng(5)
    worst = 0.0
    for k in range(0, round(handles.duration_s / 1e-3) + 1):
        t = k * 1e-3
        qt, vt, at = q_d.value(t)[:, 0], v_d.value(t)[:, 0], a_d.value(t)[:, 0]
        q, v = qt + rng.normal(0, 0.05, 20), vt + rng.normal(0, 0.5, 20)
        context.SetTime(t)
        plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
        model.plant.SetPositionsAndVelocities(own, np.concatenate([qt, vt]))
        dynamics = (model.plant.CalcMassMatrix(own) @ at + model.plant.CalcBiasTerm(own)
                    - model.plant.CalcGravityGeneralizedForces(own) + damping * vt)
        expected = kp * (qt - q) + kd * (vt - v) + dynamics
        actuation = plant.get_actuation_input_port().Eval(plant_context)
        worst = max(worst, float(np.max(np.abs(actuation - kd * v - expected))))
    assert worst < 0.005, worst  # N m: the 5 ms cubic through exact samples errs by < 3e-3 N m


def test_unknown_gravity_mode_is_refused_before_anything_runs():
    with pytest.raises(TaskError, match="gravity_compensation"):
        make_macarena_diagram(scenario_for("joint-torque", JointTorqueConfig(gravity_compensation="psychic")))


def test_measured_gravity_gives_nearly_the_same_dance(run_folder, tmp_path):
    """g(q) from the state instead of g(q_d): the tracking error is small, so the jerk barely moves."""
    planned = pd.read_csv(run_folder / "subtasks.csv")
    measured = run_macarena("joint-torque", config=JointTorqueConfig(gravity_compensation="measured"),
                            out=tmp_path / "measured", progress=False).subtasks
    assert measured["reached"].all()
    np.testing.assert_allclose(measured["jerk_m2_s5"], planned["jerk_m2_s5"], rtol=0.05)
