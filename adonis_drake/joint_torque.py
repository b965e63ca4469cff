"""The joint-space PD torque controller of paper Section 6, built only from Drake's C++ systems.

T = kp (theta_d - theta) + kd (theta_dot_d - theta_dot) + g on every joint, with theta_d from a
C2 spline through key postures (`plan.py`). Choice: the gravity term covers every joint, arms
included (the paper's servos balance only the waist and neck explicitly); without it the arms
would sag ~4 deg under these gains and the palm targets would be missed or need much stiffer (and
jerkier) servos.

Choice: by default g is the gravity torque of the *desired* posture, g(theta_d(t)) (PD with
desired-gravity feedforward; Takegaki & Arimoto 1981, Tomei 1991). It differs from the measured
g(theta) only by the tracking error times the gravity stiffness (<= 0.2 N m here; jerk within 2%),
and it is known from the plan, so the per-step inverse dynamics leaves the loop.
`gravity_compensation="measured"` computes g(theta) from the state at every step instead
(`InverseDynamics`); "none" is the paper's plain PD.

Wiring: everything that depends on time alone, kp theta_d + kd theta_dot_d (+ g(theta_d)), is one
`PiecewisePolynomial` played by one `TrajectorySource` ("posture_feedforward"), and the feedback
-kp theta - kd theta_dot is one `MatrixGain` on the plant's state; an `Adder` sums them. This is
the same law as a desired-state source feeding a PD system, with a third of the polynomial
evaluations per step (20 instead of 60: value and rate of theta_d, and g): the dance then costs
little more than the plant alone (`make bench`).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from adonis_drake.model import NUM_DOF, Adonis
from adonis_drake.plan import (
    DEFAULT_POSTURES_PATH,
    JointTorquePlan,
    load_joint_torque_postures,
    make_joint_torque_plan,
    subtask_schedule,
)
from adonis_drake.ports import ControllerPorts
from adonis_drake.servos import PdGains, add_gravity_compensation, add_pd_feedback
from adonis_drake.tasks import Task, TaskError, model_limits_deg


@dataclass
class JointTorqueConfig:
    """Configuration of the joint-torque controller."""

    gains: PdGains = field(default_factory=PdGains)  # per-joint PD gains, constant through the dance
    postures_path: str = str(DEFAULT_POSTURES_PATH)  # key-posture file
    lead_in_s: float = 0.25  # rest at the neutral posture before subtask 1, s
    settle_s: float = 0.5  # rest after the last subtask, s
    gravity_compensation: str = "planned"  # "planned" g(q_d(t)), "measured" g(q), or "none"

    def validate(self, path: str = "<joint-torque config>") -> None:
        """Raises TaskError on an unknown gravity-compensation mode."""
        if self.gravity_compensation not in GRAVITY_MODES:
            raise TaskError(path, "gravity_compensation",
                            f"unknown mode {self.gravity_compensation!r}; expected one of {GRAVITY_MODES}")


GRAVITY_MODES = ("planned", "measured", "none")


# Knot spacing of the feedforward spline within a subtask, s. The PD part is reproduced exactly
# (cubic Hermite pieces through exact values and rates, with every key-posture time a knot); the
# gravity part is a C2 spline through exact samples, within 1e-3 N m of g(q_d(t)) at every plant
# step (tested). Sampling g at every step would add 0.3 s to the diagram build.
FEEDFORWARD_KNOT_SPACING_S = 0.01


def feedforward_trajectory(adonis: Adonis, plan: JointTorquePlan, gains: PdGains, *,
                           gravity: bool) -> PiecewisePolynomial:
    """u_ff(t) = Kp q_d(t) + Kd q_d'(t) (+ g(q_d(t)) when `gravity`): the time-only part of the PD law.

    Built subtask by subtask like q_d (at rest at both ends of each) and held before and after.
    """
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    kp, kd = (v[:, None] for v in gains.vectors())

    def gravity_torque(positions: np.ndarray) -> np.ndarray:
        out = np.zeros((NUM_DOF, positions.shape[1]))
        if gravity:
            for k in range(positions.shape[1]):
                plant.SetPositions(context, positions[:, k])
                out[:, k] = -plant.CalcGravityGeneralizedForces(context)
        return out

    def held(t0: float, t1: float, q: np.ndarray) -> PiecewisePolynomial:
        u = kp * q + gravity_torque(q)
        return PiecewisePolynomial.ZeroOrderHold([t0, t1], np.hstack([u, u]))

    zero = np.zeros((NUM_DOF, 1))
    first, last = plan.timings[0].start_s, plan.timings[-1].end_s
    trajectory = held(0.0, first, plan.segment_knots[0][:, :1])
    for times, q_d in zip(plan.segment_times, plan.subtask_splines(), strict=True):
        t0, t1 = float(times[0]), float(times[-1])
        grid = np.linspace(t0, t1, max(2, math.ceil((t1 - t0) / FEEDFORWARD_KNOT_SPACING_S)) + 1)
        knots = np.unique(np.concatenate([grid, times]))
        knots = knots[np.concatenate([[True], np.diff(knots) > 1e-9])]
        q = q_d.vector_values(knots)
        v = q_d.derivative(1).vector_values(knots)
        a = q_d.derivative(2).vector_values(knots)
        piece = PiecewisePolynomial.CubicHermite(knots, kp * q + kd * v, kp * v + kd * a)
        if gravity:
            piece = piece + PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
                knots, gravity_torque(q), zero, zero)
        trajectory.ConcatenateInTime(piece)
    trajectory.ConcatenateInTime(held(last, plan.end_s, plan.segment_knots[-1][:, -1:]))
    return trajectory


def add_joint_torque_controller(builder: DiagramBuilder, adonis: Adonis, task: Task,
                                config: JointTorqueConfig) -> ControllerPorts:
    """Plans the dance, adds the feedforward spline source, the PD feedback and the subtask clock."""
    config.validate()
    postures = load_joint_torque_postures(config.postures_path, limits_deg=model_limits_deg(adonis))
    plan = make_joint_torque_plan(task, postures, lead_in_s=config.lead_in_s, settle_s=config.settle_s)
    feedforward = builder.AddNamedSystem("posture_feedforward", TrajectorySource(feedforward_trajectory(
        adonis, plan, config.gains, gravity=config.gravity_compensation == "planned")))
    terms = [feedforward.get_output_port(), add_pd_feedback(builder, adonis, config.gains, name="joint_pd")]
    if config.gravity_compensation == "measured":
        terms.append(add_gravity_compensation(builder, adonis, name="joint_pd"))
    torque = builder.AddNamedSystem("joint_pd_torque", Adder(len(terms), NUM_DOF))
    for i, port in enumerate(terms):
        builder.Connect(port, torque.get_input_port(i))
    builder.Connect(torque.get_output_port(), adonis.plant.get_actuation_input_port())
    schedule = subtask_schedule(plan.timings, plan.end_s, adonis.plant.time_step())
    clock = builder.AddNamedSystem("subtask_clock", TrajectorySource(schedule))
    # The subtask is a function of time here: the log reads it off the schedule (a logger of the
    # clock cost 2% of a step); the clock's port stays the controller's active_subtask output.
    return ControllerPorts(active_subtask=clock.get_output_port(), end_s=plan.end_s, subtask_schedule=schedule)
