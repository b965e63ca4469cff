"""The joint-space PD torque controller of paper Section 6, in the design card's shape.

    desired_posture (TrajectorySource of q_d(t), q_d'(t)) --desired_state--> joint_pd --> plant
    planned_dynamics or planned_gravity (TrajectorySource of tau_ff(t)) --feedforward_torque-->

T = kp (theta_d - theta) + kd (theta_dot_d - theta_dot) + tau_ff on every joint, with theta_d the
trajectory through key postures (planned by IK from the dance, `planning.ik_postures`, or read
from a posture file; timed by `planning.key_postures`); `joint_pd` is the shared PD sub-diagram of
C++ systems (`controllers.servos`).

Choice: the feedforward covers every joint, arms included (the paper's servos balance only the
waist and neck explicitly); without gravity in it the arms would sag ~4 deg under these gains.
`planned` (the paper's setting) feeds g(theta_d(t)), the gravity torque of the *desired* posture
(PD with desired-gravity feedforward; Takegaki & Arimoto 1981, Tomei 1991): it differs from the
measured g(theta) only by the tracking error times the gravity stiffness (<= 0.2 N m here; jerk
within 2%). `planned_dynamics` (the standard scenario) feeds the plan's whole inverse dynamics, so
the arm follows the collision-free plan within ~2 deg where the PD alone lagged 19 deg. Either is
known from the plan and played as a trajectory: no inverse dynamics runs per step.
`gravity_compensation: measured` computes g(theta) from the state at every step
(`InverseDynamics`); `none` is the paper's plain PD.

`path: cartesian` replaces each subtask's joint-space path with one that moves the palm on the
minimum-jerk path through the same via palms (`planning.cartesian_paths`): same key postures, same
via palms, so the same via-point bound, which the palm then nearly attains.
"""

import math

import numpy as np
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.framework import DiagramBuilder
from pydrake.trajectories import PiecewisePolynomial

from adonis_drake.controllers.joint_torque.config import JointTorqueConfig
from adonis_drake.controllers.plan import key_postures, plan_settings, planned_via_points_W
from adonis_drake.controllers.ports import ControllerPorts, add_trajectory_source
from adonis_drake.controllers.servos import add_joint_pd, check_gains
from adonis_drake.model import NUM_DOF, Adonis
from adonis_drake.planning.cartesian_paths import cartesian_postures
from adonis_drake.planning.key_postures import (
    JointTorquePlan,
    make_joint_torque_plan,
    subtask_schedule,
)
from adonis_drake.tasks import Task

# Knot spacing of the planned feedforward torque, s: a cubic spline through exact samples of
# g(q_d(t)) at 10 ms is within 1e-3 N m of it at every plant step, one of the inverse dynamics (a
# faster-varying torque) at 5 ms within 3e-3 N m (both tested). Sampling at every step would only
# slow the diagram build.
KNOT_SPACING_S = {"gravity": 0.01, "dynamics": 0.005}


def planned_feedforward_trajectory(adonis: Adonis, plan: JointTorquePlan, *,
                                   motion: bool = False) -> PiecewisePolynomial:
    """The torque the plan needs, as a trajectory built subtask by subtask like q_d and held before
    the first and after the last: g(q_d(t)), which holds the desired posture against gravity, or
    with `motion` the whole inverse dynamics M(q_d) q_d'' + C(q_d, q_d') q_d' - g(q_d) + D q_d'
    (D the URDF's joint damping, not the servos' share of the plant's: gravity and damping enter as
    the plant's force elements)."""
    plant = adonis.plant
    context = adonis.body_context()
    forces = MultibodyForces(plant)

    def torque(q: np.ndarray, v: np.ndarray | None = None, vdot: np.ndarray | None = None) -> np.ndarray:
        """The torque at one desired state: the inverse dynamics with `motion`, else gravity's."""
        plant.SetPositions(context, q)
        if not motion:
            return -plant.CalcGravityGeneralizedForces(context)
        plant.SetVelocities(context, np.zeros(NUM_DOF) if v is None else v)
        plant.CalcForceElementsContribution(context, forces)
        return plant.CalcInverseDynamics(context, np.zeros(NUM_DOF) if vdot is None else vdot, forces)

    def held(t0: float, t1: float, q: np.ndarray) -> PiecewisePolynomial:
        tau = torque(q[:, 0]).reshape(-1, 1)
        return PiecewisePolynomial.ZeroOrderHold([t0, t1], np.hstack([tau, tau]))

    def sampled(t0: float, t1: float, q_d) -> PiecewisePolynomial:
        pieces = max(3, math.ceil((t1 - t0) / KNOT_SPACING_S["dynamics" if motion else "gravity"]))
        knots = np.linspace(t0, t1, pieces + 1)
        orders = (0, 1, 2) if motion else (0,)
        samples = np.column_stack([torque(*(q_d.EvalDerivative(t, n)[:, 0] for n in orders)) for t in knots])
        if motion:  # not-a-knot ends: the torque's slope is not zero where a piece of q_d ends
            return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(knots, samples, False)
        zero = np.zeros((NUM_DOF, 1))  # g(q_d) is flat where q_d is at rest, at a subtask's ends
        return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(knots, samples, zero, zero)

    trajectory = held(0.0, plan.timings[0].start_s, plan.segment_knots[0][:, :1])
    for times, q_d in zip(plan.segment_times, plan.subtask_trajectories(), strict=True):
        # g(q_d) is C2 like q_d and is sampled across the subtask; q_d'' is only continuous at q_d's
        # knots (its path is a C2 cubic spline), so the inverse dynamics is sampled between them.
        edges = times if motion else times[[0, -1]]
        for t0, t1 in zip(edges[:-1], edges[1:], strict=True):
            trajectory.ConcatenateInTime(sampled(float(t0), float(t1), q_d))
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
    postures = key_postures(config.postures_path, adonis, task)
    timing = dict(lead_in_s=config.lead_in_s, settle_s=config.settle_s, postures_path=config.postures_path or None,
                  time_scaling=config.time_scaling)
    joint_plan = make_joint_torque_plan(task, postures, **timing)
    plan = (make_joint_torque_plan(task, cartesian_postures(task, postures, plan_settings()), **timing)
            if config.path == "cartesian" else joint_plan)
    plant = adonis.plant
    desired = add_trajectory_source(builder, "desired_posture", plan.trajectory(), "desired_state",
                                    output_derivative_order=1)
    mode = {"planned": "input", "planned_dynamics": "input", "measured": "measured",
            "none": "none"}[config.gravity_compensation]
    pd = add_joint_pd(builder, adonis, config.gains, name="joint_pd", gravity=mode)
    builder.Connect(desired.get_output_port(), pd.GetInputPort("desired_state"))
    if mode == "input":
        motion = config.gravity_compensation == "planned_dynamics"
        feedforward = add_trajectory_source(builder, "planned_dynamics" if motion else "planned_gravity",
                                            planned_feedforward_trajectory(adonis, plan, motion=motion),
                                            "feedforward_torque")
        builder.Connect(feedforward.get_output_port(), pd.GetInputPort("feedforward_torque"))
    builder.Connect(pd.GetOutputPort("actuation"), plant.get_actuation_input_port())
    schedule = add_trajectory_source(builder, "subtask_schedule",
                                     subtask_schedule(plan.timings, plan.end_s, plant.time_step()), "active_subtask")
    return ControllerPorts(active_subtask=schedule.GetOutputPort("active_subtask"), end_s=plan.end_s,
                           via_points_W=planned_via_points_W(adonis, task, joint_plan))
