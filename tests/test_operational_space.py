"""The operational-space law (controllers/operational_space): checked at sampled states against its
design by independent routes, not by restating the code: the palms accelerate as the task asks
(forward dynamics of the commanded torque through Drake's M, J and Jdot v), and the null-space
posture torque moves no palm."""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable

from adonis_drake.controllers.operational_space import OperationalSpaceConfig
from adonis_drake.controllers.operational_space.system import ARM, OperationalSpaceSystem
from adonis_drake.model import HANDS, NUM_DOF, make_adonis_diagram

# No damped least squares and no limit push: the bare law, whose palm acceleration is exact.
BARE = OperationalSpaceConfig(singular_damping=0.0, limit_zone_deg=0.0)
TRUNK = np.array([i for i in range(NUM_DOF) if i not in ARM])


@pytest.fixture(scope="module")
def adonis():
    return make_adonis_diagram()[1]


def _states(adonis, n: int = 5):
    """(q, v, q_d, v_d, a_d) at random bent-arm states (away from the straight arm's singularity)."""
    rng = np.random.default_rng(4)
    lower, upper = adonis.plant.GetPositionLowerLimits(), adonis.plant.GetPositionUpperLimits()
    for _ in range(n):
        q = rng.uniform(0.3 * lower, 0.3 * upper)
        q[ARM[3::7]] = rng.uniform(0.5, 1.5, 2)  # the elbows bent
        yield (q, rng.normal(0, 0.5, NUM_DOF), q + rng.normal(0, 0.05, NUM_DOF), rng.normal(0, 0.5, NUM_DOF),
               rng.normal(0, 2.0, NUM_DOF))


def _palm_acceleration(adonis, q, v, tau_arm, a_trunk) -> np.ndarray:
    """(12,) both palms' spatial accelerations [turn; move] when the arms take tau_arm and the trunk
    accelerates at a_trunk: M's arm block solved for the arms' accelerations, by Drake's dynamics."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
    M = plant.CalcMassMatrix(context)
    damping = np.array([plant.get_joint(j).default_damping_vector()[0] for j in plant.GetJointIndices()
                        if plant.get_joint(j).num_velocities() == 1])
    bias = plant.CalcBiasTerm(context) - plant.CalcGravityGeneralizedForces(context) + damping * v
    vdot = np.zeros(NUM_DOF)
    vdot[TRUNK] = a_trunk
    rhs = tau_arm - bias[ARM] - M[np.ix_(ARM, TRUNK)] @ a_trunk
    vdot[ARM] = np.linalg.solve(M[np.ix_(ARM, ARM)], rhs)
    world = plant.world_frame()
    out = []
    for hand in HANDS:
        frame = adonis.palm_frame(hand)
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        b = plant.CalcBiasSpatialAcceleration(context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        out.append(J @ vdot + b.get_coeffs())
    return np.concatenate(out)


def _designed_acceleration(adonis, config, q, v, q_d, v_d, a_d) -> np.ndarray:
    """(12,) what the task asks: the plan's palm acceleration plus Kd and Kp times the pose errors,
    the plan's arms placed on the measured trunk (the task is the palms' place on the body)."""
    plant, world = adonis.plant, adonis.plant.world_frame()
    q_d, v_d = q_d.copy(), v_d.copy()
    q_d[TRUNK], v_d[TRUNK] = q[TRUNK], v[TRUNK]
    measured, planned = plant.CreateDefaultContext(), plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(measured, np.concatenate([q, v]))
    plant.SetPositionsAndVelocities(planned, np.concatenate([q_d, v_d]))
    kp, kd = config.task_gains(config.task_frequency_hz)
    out = []
    for hand in HANDS:
        frame = adonis.palm_frame(hand)
        X, X_d = frame.CalcPoseInWorld(measured), frame.CalcPoseInWorld(planned)
        V, V_d = frame.CalcSpatialVelocityInWorld(measured), frame.CalcSpatialVelocityInWorld(planned)
        J_d = plant.CalcJacobianSpatialVelocity(planned, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        b_d = plant.CalcBiasSpatialAcceleration(planned, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        turn = RotationMatrix(X_d.rotation().matrix() @ X.rotation().inverse().matrix()).ToAngleAxis()
        error = np.r_[turn.angle() * turn.axis(), X_d.translation() - X.translation()]
        rate = V_d.get_coeffs() - V.get_coeffs()
        out.append(J_d @ a_d + b_d.get_coeffs() + kd * rate + kp * error)
    return np.concatenate(out)


@pytest.mark.oracle
def test_the_commanded_torque_gives_the_palms_the_designed_acceleration(adonis):
    """At sampled states both palms accelerate as a_d + Kd e' + Kp e (orientation and position),
    when the trunk accelerates as planned: the decoupled second-order task the law is built for."""
    system = OperationalSpaceSystem(adonis, BARE, 0.004)
    for q, v, q_d, v_d, a_d in _states(adonis):
        tau = system.torque(q, v, q_d, v_d, a_d)
        got = _palm_acceleration(adonis, q, v, tau[ARM], a_d[TRUNK])
        want = _designed_acceleration(adonis, BARE, q, v, q_d, v_d, a_d)
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-7 * np.abs(want).max())


@pytest.mark.oracle
def test_the_null_space_posture_torque_moves_no_palm(adonis):
    """The torques with the posture servo on and off differ by the null-space term alone: it gives
    the palms no acceleration (<= 1e-6 of what the task term gives them)."""
    on = OperationalSpaceSystem(adonis, dataclasses.replace(BARE, null_space_frequency_hz=2.0), 0.004)
    off = OperationalSpaceSystem(adonis, dataclasses.replace(BARE, null_space_frequency_hz=0.0), 0.004)
    for q, v, q_d, v_d, a_d in _states(adonis):
        tau_on, tau_off = on.torque(q, v, q_d, v_d, a_d), off.torque(q, v, q_d, v_d, a_d)
        assert np.linalg.norm(tau_on[ARM] - tau_off[ARM]) > 1.0  # the posture servo does push
        null = _palm_acceleration(adonis, q, v, tau_on[ARM], a_d[TRUNK]) - _palm_acceleration(
            adonis, q, v, tau_off[ARM], a_d[TRUNK])
        task = _palm_acceleration(adonis, q, v, tau_off[ARM], a_d[TRUNK])
        assert np.abs(null).max() <= 1e-6 * np.abs(task).max(), (np.abs(null).max(), np.abs(task).max())


def _released(adonis_offsets: dict[str, float], duration_s: float = 0.4):
    """A run of the law alone toward a still posture (a bent right arm), the arm started off it by
    `adonis_offsets` (joint -> deg): (times, the right palm's position errors (N, 3), m, and its
    orientation errors (N,), rad), each against the task's target (the plan's arm on the trunk
    where it is)."""
    import math

    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

    from adonis_drake.controllers.servos import add_joint_pd
    from adonis_drake.model import JOINT_NAMES, add_adonis

    # The law computed at every plant step: the design itself. At the scenario's 250 Hz the reach
    # below settles 13 % later (0.175 s): each computation reaches the plant a period late, which
    # the state's prediction only partly makes up (docs/operational_space.md).
    config = OperationalSpaceConfig(control_rate_hz=1000.0)
    builder = DiagramBuilder()
    _, kd = config.servo_gains.vectors()
    body = add_adonis(builder, self_contact=False, servo_damping=kd)
    plant = body.plant
    q_d = np.zeros(NUM_DOF)
    for name, deg in (("right_shoulder_flexion", 40), ("right_elbow_flexion", 70), ("left_elbow_flexion", 20)):
        q_d[JOINT_NAMES.index(name)] = math.radians(deg)
    law = builder.AddSystem(OperationalSpaceSystem(body, config, config.control_period_s(plant.time_step())))
    motion = builder.AddSystem(ConstantVectorSource(np.concatenate([q_d, np.zeros(2 * NUM_DOF)])))
    posture = builder.AddSystem(ConstantVectorSource(np.concatenate([q_d, np.zeros(NUM_DOF)])))
    servo = add_joint_pd(builder, body, config.servo_gains, name="trunk_servo", gravity="input")
    builder.Connect(plant.get_state_output_port(), law.GetInputPort("plant_state"))
    builder.Connect(motion.get_output_port(), law.GetInputPort("desired_motion"))
    builder.Connect(posture.get_output_port(), servo.GetInputPort("desired_state"))
    builder.Connect(law.GetOutputPort("feedforward_torque"), servo.GetInputPort("feedforward_torque"))
    builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
    logger = builder.AddSystem(VectorLogSink(2 * NUM_DOF))
    builder.Connect(plant.get_state_output_port(), logger.get_input_port())
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    q0 = q_d.copy()
    for name, deg in adonis_offsets.items():
        q0[JOINT_NAMES.index(name)] += math.radians(deg)
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), q0)
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    log = logger.FindLog(context)
    fk = plant.CreateDefaultContext()

    def palm(q):
        plant.SetPositions(fk, q)
        return body.palm_frame("right").CalcPoseInWorld(fk)

    positions, turns = [], []
    for x in log.data().T:
        q = x[:NUM_DOF]
        planned = q_d.copy()
        planned[TRUNK] = q[TRUNK]
        X, X_d = palm(q), palm(planned)
        positions.append(X.translation() - X_d.translation())
        turns.append(RotationMatrix(X_d.rotation().matrix() @ X.rotation().inverse().matrix()).ToAngleAxis().angle())
    return log.sample_times(), np.array(positions), np.array(turns), config


def _critically_damped(t: np.ndarray, frequency_hz: float) -> np.ndarray:
    """(1 + w t) exp(-w t): a critically damped error's share of its start, from rest."""
    omega = 2 * np.pi * frequency_hz
    return (1 + omega * t) * np.exp(-omega * t)


@pytest.mark.oracle
def test_a_single_reach_decays_as_the_designed_critically_damped_system():
    """The right palm started 2-6 cm off a still target: its position error follows e0 (1 + w t)
    exp(-w t), the critically damped response at the task's frequency, within 10 % of e0 at every
    millisecond, with no overshoot beyond 10 % of e0, and settles (2 %) within 10 % of 5.83 / w."""
    t, errors, _, config = _released({"right_shoulder_flexion": 6.0, "right_elbow_flexion": -5.0})
    e0 = errors[0]
    size = np.linalg.norm(e0)
    assert 0.02 < size < 0.06
    assert np.abs(errors - np.outer(_critically_damped(t, config.task_frequency_hz), e0)).max() <= 0.1 * size
    assert (errors @ e0 / size).min() >= -0.1 * size  # overshoot
    settled = t[np.flatnonzero(np.linalg.norm(errors, axis=1) > 0.02 * size)[-1]]
    design = 5.83 / (2 * np.pi * config.task_frequency_hz)
    assert abs(settled - design) <= 0.1 * design, settled


@pytest.mark.oracle
def test_a_palm_turned_off_its_orientation_turns_back_as_designed():
    """The right palm started 20 deg turned about the forearm (its pronation): the orientation error
    angle follows theta0 (1 + w t) exp(-w t) at the orientation task's frequency within 10 % of
    theta0, and is below 2 % of it by 1.1 x the design's settling time."""
    t, _, turns, config = _released({"right_wrist_pronation": 20.0})
    theta0 = turns[0]
    assert np.radians(15) < theta0 < np.radians(25)
    assert np.abs(turns - theta0 * _critically_damped(t, config.orientation_frequency_hz)).max() <= 0.1 * theta0
    design = 5.83 / (2 * np.pi * config.orientation_frequency_hz)
    assert turns[t >= 1.1 * design].max() <= 0.02 * theta0
