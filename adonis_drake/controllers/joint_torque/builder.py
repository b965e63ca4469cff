"""The joint-space PD torque controller of paper Section 6, in the design card's shape.

    desired_posture (TrajectorySource of q_d(t), q_d'(t)) --desired_state--> joint_pd --> plant
    planned_gravity (TrajectorySource of g(q_d(t)))  --feedforward_torque-->

T = kp (theta_d - theta) + kd (theta_dot_d - theta_dot) + g on every joint, with theta_d the C2
spline through key postures (planned by IK from the dance, `planning.ik_postures`, or read from a
posture file; timed by `planning.key_postures`); `joint_pd` is the shared gravity-compensated
PD sub-diagram of C++ systems (`controllers.servos`).

Choice: the gravity term covers every joint, arms included (the paper's servos balance only the
waist and neck explicitly); without it the arms would sag ~4 deg under these gains and the palm
targets would be missed or need much stiffer (and jerkier) servos. By default g is the gravity
torque of the *desired* posture, g(theta_d(t)) (PD with desired-gravity feedforward; Takegaki &
Arimoto 1981, Tomei 1991), known from the plan and played as a second trajectory: it differs from
the measured g(theta) only by the tracking error times the gravity stiffness (<= 0.2 N m here;
jerk within 2%), and no inverse dynamics runs per step. `gravity_compensation: measured` computes
g(theta) from the state at every step (`InverseDynamics`); `none` is the paper's plain PD.
"""

import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from adonis_drake.controllers.joint_torque.config import JointTorqueConfig
from adonis_drake.controllers.plan import key_postures
from adonis_drake.controllers.ports import ControllerPorts
from adonis_drake.controllers.servos import add_joint_pd, check_gains
from adonis_drake.model import NUM_DOF, Adonis
from adonis_drake.planning.key_postures import (
    JointTorquePlan,
    make_joint_torque_plan,
    subtask_schedule,
)
from adonis_drake.tasks import Task

# Knot spacing of the planned-gravity spline within a subtask, s: a C2 spline through exact
# samples of g(q_d(t)), within 1e-3 N m of it at every plant step (tested). Sampling g at every
# step would add 0.3 s to the diagram build.
GRAVITY_KNOT_SPACING_S = 0.01


def planned_gravity_trajectory(adonis: Adonis, plan: JointTorquePlan) -> PiecewisePolynomial:
    """g(q_d(t)), the torque that holds the desired posture against gravity, as a trajectory:
    built subtask by subtask like q_d, and held before the first and after the last."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()

    def gravity(positions: np.ndarray) -> np.ndarray:
        out = np.empty((NUM_DOF, positions.shape[1]))
        for k in range(positions.shape[1]):
            plant.SetPositions(context, positions[:, k])
            out[:, k] = -plant.CalcGravityGeneralizedForces(context)
        return out

    def held(t0: float, t1: float, q: np.ndarray) -> PiecewisePolynomial:
        g = gravity(q)
        return PiecewisePolynomial.ZeroOrderHold([t0, t1], np.hstack([g, g]))

    zero = np.zeros((NUM_DOF, 1))
    trajectory = held(0.0, plan.timings[0].start_s, plan.segment_knots[0][:, :1])
    for times, q_d in zip(plan.segment_times, plan.subtask_splines(), strict=True):
        t0, t1 = float(times[0]), float(times[-1])
        knots = np.linspace(t0, t1, max(2, math.ceil((t1 - t0) / GRAVITY_KNOT_SPACING_S)) + 1)
        trajectory.ConcatenateInTime(PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            knots, gravity(q_d.vector_values(knots)), zero, zero))
    trajectory.ConcatenateInTime(held(plan.timings[-1].end_s, plan.end_s, plan.segment_knots[-1][:, -1:]))
    return trajectory


def validate(config: JointTorqueConfig, adonis: Adonis, task: Task | None = None) -> None:
    """Every setting, before anything is built: the mode, the times, the gains' stability bound, and
    (with the dance) the key postures."""
    config.validate()
    check_gains(config.gains, adonis, None, "gains")
    if task is not None:
        key_postures(config.postures_path, adonis, task)


def add_joint_torque_controller(builder: DiagramBuilder, adonis: Adonis, task: Task,
                                config: JointTorqueConfig) -> ControllerPorts:
    """Plans the dance and adds the desired-posture source, the planned gravity, the PD and the
    subtask schedule."""
    validate(config, adonis)
    plan = make_joint_torque_plan(task, key_postures(config.postures_path, adonis, task), lead_in_s=config.lead_in_s,
                                  settle_s=config.settle_s, postures_path=config.postures_path or None)
    plant = adonis.plant
    desired = builder.AddNamedSystem("desired_posture", TrajectorySource(plan.trajectory(), output_derivative_order=1))
    mode = {"planned": "input", "measured": "measured", "none": "none"}[config.gravity_compensation]
    pd = add_joint_pd(builder, adonis, config.gains, name="joint_pd", gravity=mode)
    builder.Connect(desired.get_output_port(), pd.GetInputPort("desired_state"))
    if config.gravity_compensation == "planned":
        gravity = builder.AddNamedSystem("planned_gravity", TrajectorySource(planned_gravity_trajectory(adonis, plan)))
        builder.Connect(gravity.get_output_port(), pd.GetInputPort("feedforward_torque"))
    builder.Connect(pd.GetOutputPort("actuation"), plant.get_actuation_input_port())
    schedule = builder.AddNamedSystem(
        "subtask_schedule", TrajectorySource(subtask_schedule(plan.timings, plan.end_s, plant.time_step())))
    return ControllerPorts(active_subtask=schedule.get_output_port(), end_s=plan.end_s)
