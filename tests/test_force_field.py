"""The convergent force-field controller: the field law, basis combination, the sequencer, the
system's outputs, its rate, timeouts, a whole run."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from oracles import min_jerk_speed_at_remaining_fraction
from pydrake.systems.analysis import Simulator

from adonis_drake.app.runs import run_macarena, run_scenario
from adonis_drake.controllers.force_field import ForceFieldConfig
from adonis_drake.controllers.force_field.law import basis_force, combine, desired_speed
from adonis_drake.controllers.force_field.system import BODIES_PULLED
from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, REPO_ROOT, make_adonis_diagram, positions_from_mapping
from adonis_drake.sim.diagrams import make_macarena_diagram
from adonis_drake.sim.scenario import load_scenario, scenario_for
from adonis_drake.sim.simulate import run

CFG = ForceFieldConfig()
LAW = CFG.field_law()


def _diagram(config=None):
    return make_macarena_diagram(scenario_for("force-field", config))


def _field(diagram):
    """The force-field system."""
    return diagram.GetSubsystemByName("force_field")


def _applied_by_body(diagram, context) -> dict[int, np.ndarray]:
    """The field's spatial forces summed per body, [torque; force] (6,), world frame (the forces on
    one body all act at one point of it)."""
    field = _field(diagram)
    totals: dict[int, np.ndarray] = {}
    points: dict[int, np.ndarray] = {}
    for force in field.GetOutputPort("spatial_forces").Eval(field.GetMyContextFromRoot(context)):
        b = int(force.body_index)
        assert np.allclose(points.setdefault(b, force.p_BoBq_B), force.p_BoBq_B)
        F = np.concatenate([force.F_Bq_W.rotational(), force.F_Bq_W.translational()])
        totals[b] = totals.get(b, np.zeros(6)) + F
    return totals


@pytest.mark.oracle
@pytest.mark.parametrize("d,D", [(0.30, 0.40), (0.20, 0.40), (0.05, 0.40), (0.39, 0.40), (0.01, 0.5)])
def test_desired_speed_is_the_min_jerk_bell_with_floor_and_linear_end(d, D):
    bell = D / CFG.reach_time_s * max(min_jerk_speed_at_remaining_fraction(d / D), CFG.bell_floor * 1.875)
    expected = min(CFG.final_gain_per_s * d, bell)
    assert desired_speed(d, D, LAW) == pytest.approx(expected, rel=2e-3)


@pytest.mark.oracle
def test_a_free_body_under_one_basis_makes_a_minimum_jerk_reach():
    """The field's purpose, from its definition: a free body (0.5 kg, no gravity) released at rest
    D = 0.4 m from the EP reaches it in about the basis' reach time T, with the minimum-jerk peak
    speed 1.875 D / T about T / 2 in, and stays there (integrated here, 0.1 ms steps)."""
    mass, D, dt = 0.5, 0.4, 1e-4
    ep = np.array([0.1, 0.1, 1.4])
    p, v = ep + D * np.array([2.0, -4.0, 1.0]) / math.sqrt(21.0), np.zeros(3)
    # The force that converges: at rest away from the EP it points at the EP; at the EP at rest it is zero.
    assert basis_force(p, v, ep, D, LAW) @ (ep - p) > 0
    np.testing.assert_allclose(basis_force(ep, v, ep, D, LAW), 0.0)
    times, speeds, distances = [], [], []
    for k in range(int(2.5 / dt)):
        v = v + dt * basis_force(p, v, ep, D, LAW) / mass
        p = p + dt * v
        times.append((k + 1) * dt)
        speeds.append(np.linalg.norm(v))
        distances.append(np.linalg.norm(p - ep))
    T = CFG.reach_time_s
    peak = int(np.argmax(speeds))
    assert speeds[peak] == pytest.approx(1.875 * D / T, rel=0.02)
    assert abs(times[peak] - T / 2) < 0.1 * T
    assert np.interp(T, times, distances) < 0.01 * D  # arrived within 1% of the reach at T
    assert max(distances[peak:]) <= D / 2 + 1e-9 and distances[-1] < 1e-6  # no overshoot back out; settled


@pytest.mark.oracle
def test_vector_sum_equilibrium_is_the_weighted_mean_and_winner_take_all_picks_one():
    a, b, w = np.array([0.2, -0.1, 1.3]), np.array([0.4, 0.1, 1.5]), 0.3

    def field(x, mode):  # D = 0: linear bases, F = -c k (x - ep)
        fa, fb = basis_force(x, np.zeros(3), a, 0.0, LAW), basis_force(x, np.zeros(3), b, 0.0, LAW)
        return combine(fa, fb, w, mode)

    mean = (1 - w) * a + w * b  # linear bases: the summed field vanishes at the weighted mean
    np.testing.assert_allclose(field(mean, "vector_sum"), 0.0, atol=1e-9)
    assert np.linalg.norm(field(a, "vector_sum")) > 1.0
    np.testing.assert_allclose(field(a, "winner_take_all"), 0.0, atol=1e-9)  # w < 0.5: a wins
    ep = combine(a, b, 0.7, "winner_take_all")
    np.testing.assert_allclose(ep, b)


@pytest.mark.oracle
def test_controller_output_before_the_dance_is_the_hold_field():
    """The forces the system applies at t = 0, from a chosen initial state, equal the hold field
    computed here from the plant's own kinematics."""
    handles = _diagram()
    diagram, adonis = handles.diagram, handles.adonis
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    q = positions_from_mapping({"right_shoulder_flexion": 20.0, "left_elbow_flexion": 30.0}, degrees=True)
    v = np.linspace(-0.5, 0.5, NUM_DOF)
    adonis.plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
    expected = []
    hold_context = adonis.plant.CreateDefaultContext()
    for hand in HANDS:
        frame = adonis.palm_frame(hand)
        p = frame.CalcPoseInWorld(plant_context).translation()
        v_WP = frame.CalcSpatialVelocityInWorld(plant_context).translational()
        hold = frame.CalcPoseInWorld(hold_context).translation()
        expected.append(CFG.field_gain_N_s_m * (-CFG.final_gain_per_s * (p - hold) - v_WP))
    simulator.Initialize()  # the initialization event computes the forces of the initial state
    # The plant is pushed by them at once: no hold to patch, the field starts at the actual state.
    applied = _applied_by_body(diagram, context)
    for i, hand in enumerate(HANDS):
        palm = applied[int(adonis.palm_frame(hand).body().index())]
        np.testing.assert_allclose(palm[3:], expected[i], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(palm[:3], 0.0, atol=1e-12)


@pytest.mark.oracle
def test_the_elbow_field_pulls_the_moving_elbow_to_the_plans_elbow_by_the_same_law():
    """Control points derived from the IK plan carry the plan's elbow position (the forearm's origin
    at that posture, by our own forward kinematics), and the field at the moving elbow is
    c (v_des - v) toward it with the palm's bell, D the elbow's distance at the switch; the resting
    arm's elbow, never moved yet, is left alone."""
    from adonis_drake.controllers.force_field.sequencer import HandsSeen, Sequencer
    from adonis_drake.controllers.plan import shared_postures
    from adonis_drake.model import REPO_ROOT
    from adonis_drake.planning.field_control_points import control_points_from_postures
    from adonis_drake.planning.field_plan import make_force_field_plan
    from adonis_drake.tasks import load_task

    _, adonis = make_adonis_diagram()
    task = load_task(REPO_ROOT / "tasks" / "macarena_ik.yaml")
    postures = shared_postures(task)
    plan = make_force_field_plan(task, control_points_from_postures(task, postures, adonis), adonis, postures=postures)
    k = [s.id for s in plan.subtasks].index(7)
    sub = plan.subtasks[k]
    context = adonis.plant.CreateDefaultContext()
    key = postures.key_posture(7)
    adonis.plant.SetPositions(context, positions_from_mapping(key.joints_deg, degrees=True))
    elbow_goal = adonis.plant.GetBodyByName("right_forearm").body_frame().CalcPoseInWorld(context).translation()
    np.testing.assert_allclose(sub.elbow_points_W[-1], elbow_goal, atol=1e-4)  # the file rounds to 0.1 mm

    config = dataclasses.replace(CFG, control_points_path="")
    sequencer = Sequencer(plan, config, np.zeros(NUM_DOF))
    rng = np.random.default_rng(7)
    p_W, e_W = rng.normal(0.0, 0.3, (2, 3)) + [0, 0, 1.2], rng.normal(0.0, 0.3, (2, 3)) + [0, 0, 1.2]
    state = dataclasses.replace(sequencer.initial_state(), started=True)
    j = len(sub.points_W) - 1
    still = np.zeros((2, 3))
    turned = np.array([np.eye(3), np.eye(3)])
    seen = HandsSeen(p_W=p_W, v_W=still, e_W=e_W, ve_W=still, R_WP=turned, w_WP=still)
    state = sequencer._switch(state, k, j, 10.0, seen)  # the goal point of subtask 7 switched on at 10 s
    e_now, ve_now = e_W + rng.normal(0.0, 0.05, (2, 3)), rng.normal(0.0, 0.3, (2, 3))
    elbow_forces = sequencer.forces_and_eps(state, 10.0 + 2 * config.blend_s, HandsSeen(
        p_W=p_W, v_W=still, e_W=e_now, ve_W=ve_now, R_WP=turned, w_WP=still)).elbow_forces_W
    D = np.linalg.norm(e_W[0] - sub.elbow_points_W[j])
    e = e_now[0] - sub.elbow_points_W[j]
    d = np.linalg.norm(e)
    bell = D / config.reach_time_s * max(min_jerk_speed_at_remaining_fraction(min(d / D, 1.0)),
                                         config.bell_floor * 1.875)
    expected = config.field_gain_N_s_m * (-(e / d) * min(config.final_gain_per_s * d, bell) - ve_now[0])
    np.testing.assert_allclose(elbow_forces[0], expected, rtol=2e-3)
    np.testing.assert_allclose(elbow_forces[1], 0.0)


@pytest.mark.oracle
def test_force_between_updates_is_the_first_order_hold_of_the_last_two():
    """Between two field updates every applied force and torque moves linearly from the earlier
    update's value to the later one's (each read from the system when it was the latest): the palm
    forces and torques (orientation mode) and the elbow forces, on the bodies they pull."""
    handles = make_macarena_diagram(load_scenario(REPO_ROOT / "scenarios" / "macarena_force_field_orientation.yaml"))
    controller = _field(handles.diagram)
    simulator = Simulator(handles.diagram)
    context = simulator.get_context()
    adonis = handles.adonis
    period = 1.0 / CFG.field_rate_hz
    bodies = [adonis.palm_frame(hand).body() for hand in HANDS]
    bodies += [adonis.plant.GetBodyByName(f"{hand}_forearm") for hand in HANDS]
    assert len(bodies) == len(BODIES_PULLED)
    # AdvanceTo(t) leaves the events at t to the next step: the update at 1.25 s (from the state at
    # 1.25 s) has run once the simulator is at 1.25 s + one period, and the update at 1.25 s + one
    # period right after it. At 1.25 s the right palm and elbow move and the palm turns (subtask 1).
    simulator.AdvanceTo(1.25 + period)
    earlier = controller.last_forces_W(context)
    simulator.AdvanceTo(1.25 + 1.4 * period)
    later = controller.last_forces_W(context)
    applied = _applied_by_body(handles.diagram, context)
    for part in (slice(3, 6), slice(0, 3)):  # forces, and the palms' torques
        assert np.linalg.norm(later[:2, part] - earlier[:2, part]) > 1e-3  # moving: a real test of the hold
    for k, body in enumerate(bodies):
        np.testing.assert_allclose(applied[int(body.index())], earlier[k] + 0.4 * (later[k] - earlier[k]),
                                   rtol=1e-9, atol=1e-9)


def test_servoed_joints_glide_by_smoothstep_to_the_point_set_points():
    """Subtask 5's first point sets right_shoulder_rotation to its plan value (the control points
    derived from the key postures): the set-point leaves its value at the switch with zero rate and
    is at smoothstep(elapsed / glide) of the way there, a quarter and a half of the glide later."""
    from adonis_drake.controllers.force_field.builder import control_points
    from adonis_drake.tasks import load_task

    handles = _diagram()
    controller = _field(handles.diagram)
    simulator = Simulator(handles.diagram)
    context = simulator.get_context()
    index = JOINT_NAMES.index("right_shoulder_rotation")
    points = {s.subtask: s.points for s in control_points(CFG, make_adonis_diagram()[1], load_task()).subtasks}
    target = math.radians(points[5][0].arm_servo_deg["shoulder_rotation"])
    port = controller.GetOutputPort("servo_command")  # [q_d; v_d; g]

    def setpoint():
        return port.Eval(controller.GetMyContextFromRoot(context))[index]

    simulator.AdvanceTo(2.5)
    before = setpoint()
    while controller.active_point(context)[0] != 5:
        before = setpoint()
        simulator.AdvanceTo(context.get_time() + 1e-3)
        assert context.get_time() < 6.0, "subtask 5 never started"
    _, point, t_on = controller.active_point(context)
    assert point == 0
    glide = CFG.servo_glide_s
    assert abs(target - before) > math.radians(10)  # a real turn, not a no-op
    # The served set-point reaches the glide's value at each field update (0.25 and 0.5 of the 1 s
    # glide are whole field periods); AdvanceTo(t) leaves the update at t to the next step.
    for fraction in (0.25, 0.5):
        simulator.AdvanceTo(t_on + fraction * glide)
        assert controller.active_point(context)[1] == 0  # still gliding toward the same point
        expected = before + fraction**2 * (3 - 2 * fraction) * (target - before)  # smoothstep
        assert setpoint() == pytest.approx(expected, abs=1e-9)  # what the servo is fed


def test_sequence_moves_through_control_points_and_skips_palm_rotations():
    handles = _diagram()
    handles.duration_s = 9.0
    log = run(handles, progress=False).to_frame()
    order = [int(x) for x in log["subtask"].loc[log["subtask"].diff().fillna(1) != 0]]
    assert order[:4] == [0, 1, 2, 5]
    assert 3 not in set(log["subtask"]) and 4 not in set(log["subtask"])
    in5 = log[log["subtask"] == 5]["control_point"]
    assert list(dict.fromkeys(in5.astype(int))) == [0, 1, 2]  # two vias, then the goal


def test_timeout_abandons_the_subtask_and_the_dance_goes_on(tmp_path):
    config = dataclasses.replace(ForceFieldConfig(), timeout_s=0.3)
    result = run_macarena("force-field", config=config, out=tmp_path / "ff", progress=False)
    table = result.subtasks
    applicable = table[table["applicable"]]
    assert not applicable["reached"].any()  # 0.3 s is too short for any reach
    assert set(result.frame["subtask"]) == {0, 1, 2, 5, 6, 7, 8, 9, 10, 11, 12}
    assert result.log.time_s[-1] < 30 * 0.3 + 1.0  # every point timed out quickly: no hang


@pytest.mark.slow
def test_full_force_field_run(tmp_path):
    result = run_macarena("force-field", out=tmp_path / "ff", progress=False)
    table = result.subtasks.set_index("subtask")
    assert list(table.index) == list(range(1, 13))
    assert not table.loc[3, "applicable"] and not table.loc[4, "applicable"]
    assert math.isnan(table.loc[3, "jerk_m2_s5"]) and math.isnan(table.loc[4, "duration_s"])
    done = table[table["applicable"]]
    assert done["reached"].all() and (done["goal_error"] <= 0.03).all()
    assert np.all(np.isfinite(done["jerk_m2_s5"])) and np.all(np.isfinite(done["min_clearance_m"]))
    log = pd.read_parquet(tmp_path / "ff" / "log.parquet")
    assert {"right_ep_x", "left_ep_z", "control_point"} <= set(log.columns)
    # Honest goals: 1-2 name "palm down", which the field does not control. Their palm-normal error
    # and elbow angle are reported, recomputed here from the logged end posture by Drake's kinematics.
    _, adonis = make_adonis_diagram()
    context = adonis.plant.CreateDefaultContext()
    for k, hand in ((1, "right"), (2, "left")):
        assert table.loc[k, "goal_status"] == "position reached, palm not controlled"
        end = log.index[log["subtask"] == k][-1] + 1  # a window ends at the first sample after it
        q = log.loc[end, [f"q_{n}" for n in JOINT_NAMES]].to_numpy(dtype=float)
        adonis.plant.SetPositions(context, q)
        normal_W = adonis.palm_frame(hand).CalcPoseInWorld(context).rotation().matrix()[:, 2]
        assert table.loc[k, "palm_normal_error_deg"] == pytest.approx(math.degrees(math.acos(-normal_W[2])), abs=0.01)
        elbow = q[JOINT_NAMES.index(f"{hand}_elbow_flexion")]
        assert table.loc[k, "elbow_flexion_deg"] == pytest.approx(math.degrees(elbow))
    # The paper's hand-placed points pull the arms through each other and the hands into the hips:
    # those steps say so (evaluation.body), the others are reached.
    rest = done.drop(index=[1, 2])
    expected = np.where(rest["min_clearance_m"] < 0, "collided", "reached")
    assert (rest["goal_status"].str.split(",").str[0] == expected).all(), rest[["goal_status", "min_clearance_m"]]
    assert (rest["min_clearance_m"] < 0).any()  # a real test of the mark


@pytest.mark.slow
@pytest.mark.oracle
def test_jerk_at_the_field_rate_is_within_ten_percent_of_a_one_kilohertz_field():
    """The field's own rate (its first-order hold) is not what the jerk measures: each subtask's
    squared jerk and duration at the default rate are those of the same dance with the field
    updated at every 1 ms plant step (an independent run), within 10%; durations within 50 ms (the
    slower field sees a point reached up to one period later, at each of up to six points)."""
    assert CFG.field_rate_hz < 1000.0
    # Four of the paper's subtasks with both hands, and with one point and several: the rate's effect
    # is per point and per reach, so more subtasks add time, not cases.
    scenario = dataclasses.replace(scenario_for("force-field", CFG), only_subtasks=[1, 2, 5, 7])
    slow = run_scenario(scenario, progress=False).subtasks
    fast = run_scenario(dataclasses.replace(scenario, controller=dataclasses.replace(CFG, field_rate_hz=1000.0)),
                        progress=False).subtasks
    done = slow["applicable"].to_numpy()
    np.testing.assert_allclose(slow["jerk_m2_s5"][done], fast["jerk_m2_s5"][done], rtol=0.10)
    np.testing.assert_allclose(slow["duration_s"][done], fast["duration_s"][done], atol=0.05)


@pytest.mark.oracle
def test_forward_model_is_exact_for_constant_acceleration_and_a_steady_turn():
    """The hands a period ahead: a palm and an elbow at constant acceleration land where
    p + v h + a h^2 / 2 puts them (kinematics by hand), and a palm turning steadily about the
    world's z axis by w h more (an elementary rotation, written out here)."""
    from adonis_drake.controllers.force_field.sequencer import HandsSeen
    from adonis_drake.controllers.force_field.system import forward_model

    h, w = 0.01, 3.0
    p, v = np.array([[0.3, -0.2, 1.1], [0.3, 0.2, 1.1]]), np.array([[0.5, 0.0, -0.2], [0.0, -0.4, 0.1]])
    a = np.array([[2.0, -1.0, 0.5], [0.0, 3.0, -2.0], [1.0, 1.0, 1.0], [-1.0, 0.0, 2.0]])

    def Rz(angle):
        c, s = math.cos(angle), math.sin(angle)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    seen = HandsSeen(p_W=p, v_W=v, e_W=p - 0.3, ve_W=2 * v, R_WP=np.array([Rz(0.2), np.eye(3)]),
                     w_WP=np.array([[0.0, 0.0, w], [0.0, 0.0, 0.0]]))
    ahead = forward_model(seen, a, h)
    for k in range(2):  # palm k, then elbow k, each moved by hand
        np.testing.assert_allclose(ahead.p_W[k], p[k] + v[k] * h + 0.5 * a[k] * h * h, atol=1e-15)
        np.testing.assert_allclose(ahead.v_W[k], v[k] + a[k] * h, atol=1e-15)
        np.testing.assert_allclose(ahead.e_W[k], p[k] - 0.3 + 2 * v[k] * h + 0.5 * a[2 + k] * h * h, atol=1e-15)
        np.testing.assert_allclose(ahead.ve_W[k], 2 * v[k] + a[2 + k] * h, atol=1e-15)
    np.testing.assert_allclose(ahead.R_WP[0], Rz(0.2 + w * h), atol=1e-12)
    np.testing.assert_allclose(ahead.R_WP[1], np.eye(3), atol=1e-15)  # not turning: stays
    np.testing.assert_allclose(ahead.w_WP, seen.w_WP)


@pytest.mark.oracle
def test_servo_gravity_from_the_thought_holds_the_measured_posture():
    """The servos' gravity term comes from the field's thought, aimed a period ahead (q + h v); at
    every step of a dance it is within 0.05 N m of Drake's gravity torque of the posture the plant is
    actually in (an InverseDynamics system of its own, gravity-compensation mode), on every joint.
    The bound: what the prediction misses is about h^2 |q''| |dg/dq| / 2, with h = 10 ms, joint
    accelerations up to ~50 rad/s^2 and |dg/dq| ~ 9 N m/rad at the shoulder: ~0.02 N m."""
    from pydrake.systems.controllers import InverseDynamics

    handles = _diagram()
    controller = _field(handles.diagram)
    plant = handles.adonis.plant
    gravity = InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation)
    gravity_context = gravity.CreateDefaultContext()
    simulator = Simulator(handles.diagram)
    context = simulator.get_context()
    port = controller.GetOutputPort("servo_command")
    worst, moving = 0.0, 0.0
    while context.get_time() < 4.0:
        simulator.AdvanceTo(context.get_time() + 1e-3)
        x = plant.get_state_output_port().Eval(plant.GetMyContextFromRoot(context))
        gravity.get_input_port_estimated_state().FixValue(gravity_context, x)
        g_true = gravity.get_output_port_generalized_force().Eval(gravity_context)
        served = port.Eval(controller.GetMyContextFromRoot(context))[2 * NUM_DOF:]
        worst = max(worst, float(np.max(np.abs(served - g_true))))
        moving = max(moving, float(np.max(np.abs(x[NUM_DOF:]))))
    assert moving > 1.0  # the arms swing (rad/s): a real test of the prediction
    assert worst < 0.05, worst
