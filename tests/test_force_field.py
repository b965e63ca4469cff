"""The convergent force-field controller: the field law, basis combination, sequencing, timeouts, a run."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from pydrake.systems.analysis import Simulator

from adonis_drake.diagrams import make_macarena_diagram
from adonis_drake.force_field import (
    ForceFieldConfig,
    _bell_table,
    basis_force,
    combine_bases,
    desired_speed,
)
from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, positions_from_mapping
from adonis_drake.runs import run_macarena
from adonis_drake.simulate import run
from adonis_drake.tasks import load_task

CFG = ForceFieldConfig()


def _min_jerk_speed_at_remaining_fraction(rho):
    """Independent route: invert 1 - rho = 10 t^3 - 15 t^4 + 6 t^5 by bisection, then 30 t^2 (1 - t)^2."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if 10 * mid**3 - 15 * mid**4 + 6 * mid**5 < 1 - rho:
            lo = mid
        else:
            hi = mid
    tau = 0.5 * (lo + hi)
    return 30 * tau**2 * (1 - tau) ** 2


@pytest.mark.parametrize("d,D", [(0.30, 0.40), (0.20, 0.40), (0.05, 0.40), (0.39, 0.40), (0.01, 0.5)])
def test_desired_speed_is_the_min_jerk_bell_with_floor_and_linear_end(d, D):
    bell = D / CFG.reach_time_s * max(_min_jerk_speed_at_remaining_fraction(d / D), CFG.bell_floor * 1.875)
    expected = min(CFG.final_gain_per_s * d, bell)
    assert desired_speed(d, D, CFG, _bell_table()) == pytest.approx(expected, rel=2e-3)


def test_field_force_equals_the_law_and_converges():
    p, v, ep = [0.3, -0.1, 1.2], [0.2, 0.0, -0.1], [0.1, 0.1, 1.4]
    e = np.subtract(p, ep)
    d = np.linalg.norm(e)
    g = desired_speed(d, 0.5, CFG, _bell_table())
    expected = CFG.field_gain_N_s_m * (-(e / d) * g - np.array(v))
    np.testing.assert_allclose(basis_force(p, v, ep, 0.5, CFG, _bell_table()), expected, rtol=1e-12)
    # The sign that converges: at rest away from the EP, the force points at the EP.
    f = np.array(basis_force(p, [0, 0, 0], ep, 0.5, CFG, _bell_table()))
    assert f @ (np.array(ep) - np.array(p)) > 0
    assert np.allclose(basis_force(ep, [0, 0, 0], ep, 0.5, CFG, _bell_table()), 0.0)


def test_vector_sum_equilibrium_is_the_weighted_mean_and_winner_take_all_picks_one():
    a, b, w = np.array([0.2, -0.1, 1.3]), np.array([0.4, 0.1, 1.5]), 0.3
    table = _bell_table()

    def field(x, mode):
        fa = basis_force(x, [0, 0, 0], a, 0.0, CFG, table, linear_only=True)
        fb = basis_force(x, [0, 0, 0], b, 0.0, CFG, table, linear_only=True)
        return np.array(combine_bases(fa, fb, a, b, w, mode)[0])

    mean = (1 - w) * a + w * b  # linear bases: the summed field vanishes at the weighted mean
    np.testing.assert_allclose(field(mean, "vector_sum"), 0.0, atol=1e-9)
    assert np.linalg.norm(field(a, "vector_sum")) > 1.0
    np.testing.assert_allclose(field(a, "winner_take_all"), 0.0, atol=1e-9)  # w < 0.5: a wins
    _, ep = combine_bases([0, 0, 0], [0, 0, 0], a, b, 0.7, "winner_take_all")
    np.testing.assert_allclose(ep, b)


def test_controller_output_before_the_dance_is_the_hold_field():
    """The forces the system applies, from a chosen state at t = 0, equal the hold field computed
    here from the plant's own kinematics."""
    handles = make_macarena_diagram("force-field", load_task())
    diagram, adonis = handles.diagram, handles.adonis
    context = diagram.CreateDefaultContext()
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    q = positions_from_mapping({"right_shoulder_flexion": 20.0, "left_elbow_flexion": 30.0}, degrees=True)
    v = np.linspace(-0.5, 0.5, NUM_DOF)
    adonis.plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
    # Independent: palm kinematics from the plant at that state, hold points from the neutral posture.
    expected = []
    hold_context = adonis.plant.CreateDefaultContext()
    for hand in HANDS:
        frame = adonis.palm_frame(hand)
        p = frame.CalcPoseInWorld(plant_context).translation()
        v_WP = frame.CalcSpatialVelocityInWorld(plant_context).translational()
        hold = frame.CalcPoseInWorld(hold_context).translation()
        expected.append(CFG.field_gain_N_s_m * (-CFG.final_gain_per_s * (p - hold) - v_WP))
    # One step: the controller's update at t = 0 reads that state; the plant then steps with its forces.
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(1e-3)
    controller = diagram.GetSubsystemByName("force_field")
    controller_context = controller.GetMyContextFromRoot(context)
    stored = controller.palm_forces_W(context)
    applied = controller.GetOutputPort("spatial_forces").Eval(controller_context)
    for i, hand in enumerate(HANDS):
        np.testing.assert_allclose(stored[3 * i:3 * i + 3], expected[i], rtol=1e-9, atol=1e-9)
        assert applied[i].body_index == adonis.palm_frame(hand).body().index()
        np.testing.assert_allclose(applied[i].F_Bq_W.translational(), expected[i], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(applied[i].F_Bq_W.rotational(), 0.0)


def test_servoed_joints_glide_by_smoothstep_to_the_point_set_points():
    """Subtask 5's first point sets right_shoulder_rotation to 75 deg (the control-point file): the
    set-point leaves its value at the switch with zero rate and is at smoothstep(elapsed / glide)
    of the way there, a quarter and a half of the glide later."""
    handles = make_macarena_diagram("force-field", load_task())
    controller = handles.diagram.GetSubsystemByName("force_field")
    simulator = Simulator(handles.diagram)
    context = simulator.get_context()
    index = JOINT_NAMES.index("right_shoulder_rotation")
    target = math.radians(75.0)
    simulator.AdvanceTo(2.5)
    before = controller.servo_setpoints(context)[index]
    while controller.active_point(context)[0] != 5:
        before = controller.servo_setpoints(context)[index]
        simulator.AdvanceTo(context.get_time() + 1e-3)
        assert context.get_time() < 6.0, "subtask 5 never started"
    _, point, t_on = controller.active_point(context)
    assert point == 0
    glide = CFG.servo_glide_s
    assert abs(target - before) > math.radians(10)  # a real turn, not a no-op
    dt = handles.adonis.plant.time_step()
    for fraction in (0.25, 0.5):
        # After AdvanceTo(t) the controller's state is what its update at t - dt wrote.
        simulator.AdvanceTo(t_on + fraction * glide + dt)
        assert controller.active_point(context)[1] == 0  # still gliding toward the same point
        expected = before + fraction**2 * (3 - 2 * fraction) * (target - before)  # smoothstep
        assert controller.servo_setpoints(context)[index] == pytest.approx(expected, abs=1e-9)


def test_sequence_moves_through_control_points_and_skips_palm_rotations():
    handles = make_macarena_diagram("force-field", load_task())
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
    log = pd.read_csv(tmp_path / "ff" / "log.csv")
    assert {"right_ep_x", "left_ep_z", "control_point"} <= set(log.columns)


def test_servo_gravity_of_the_first_step_is_that_of_the_initial_posture():
    """Whatever posture a run starts from, the servos' first gravity torques are -tau_g(q0)
    (computed here by Drake), not those of the default posture."""
    from adonis_drake.force_field import _G

    handles = make_macarena_diagram("force-field", load_task())
    diagram, plant = handles.diagram, handles.adonis.plant
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    q0 = positions_from_mapping({"waist_flexion": 15.0, "right_shoulder_flexion": 40.0}, degrees=True)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0)
    simulator.Initialize()
    controller = diagram.GetSubsystemByName("force_field")
    stored = controller.GetMyContextFromRoot(context).get_discrete_state_vector().value()[_G:_G + NUM_DOF]
    reference = plant.CreateDefaultContext()
    plant.SetPositions(reference, q0)
    np.testing.assert_allclose(stored, -plant.CalcGravityGeneralizedForces(reference), rtol=0, atol=1e-10)
