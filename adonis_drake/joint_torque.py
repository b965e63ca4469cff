"""The joint-space PD torque controller of paper Section 6, built only from Drake's C++ systems.

T = kp (theta_d - theta) + kd (theta_dot_d - theta_dot) + g on every joint, with theta_d from a
C2 spline through key postures (`plan.py`) fed by a `TrajectorySource` that also outputs its
derivative. Choice: the gravity term covers every joint, arms included (the paper's servos
balance only the waist and neck explicitly); without it the arms would sag ~4 deg under these
gains and the palm targets would be missed or need much stiffer (and jerkier) servos.

Choice: by default g is the gravity torque of the *desired* posture, g(theta_d(t)), computed once
from the plan at every plant step and played back by a second `TrajectorySource` (PD with
desired-gravity feedforward, Takegaki & Arimoto 1981; Tomei 1991). It differs from the measured
g(theta) only by the tracking error times the gravity stiffness (<= 0.2 N m here), and it takes
the per-step inverse dynamics out of the loop: the dance then costs about what the plant alone
costs (`make bench`). `gravity_compensation="measured"` computes g(theta) from the state at every
step instead (`InverseDynamics`); "none" is the paper's plain PD.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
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
from adonis_drake.servos import PdGains, add_gravity_compensated_pd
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


# Knot spacing of the planned gravity torque, s: a C2 spline through exact samples this far apart
# is within 1e-3 N m of g(q_d(t)) at every plant step (tested); sampling every step would add
# 0.3 s to the diagram build.
GRAVITY_KNOT_SPACING_S = 0.01


def planned_gravity_trajectory(adonis: Adonis, plan: JointTorquePlan) -> PiecewisePolynomial:
    """-tau_g(q_d(t)), the torque that holds the desired posture against gravity, as a spline.

    Built like q_d itself (one C2 spline per subtask, held before and after): at a subtask's ends
    q_d is at rest, so the torque's rate (dg/dq) q_d' is exactly zero there too.
    """
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    q_d = plan.trajectory()

    def torques(times: np.ndarray) -> np.ndarray:
        positions = q_d.vector_values(times)
        out = np.empty((NUM_DOF, len(times)))
        for k in range(len(times)):
            plant.SetPositions(context, positions[:, k])
            out[:, k] = -plant.CalcGravityGeneralizedForces(context)
        return out

    zero = np.zeros((NUM_DOF, 1))
    first, last = plan.timings[0].start_s, plan.timings[-1].end_s
    trajectory = PiecewisePolynomial.ZeroOrderHold([0.0, first], np.hstack([torques(np.array([first]))] * 2))
    for times in plan.segment_times:
        t0, t1 = float(times[0]), float(times[-1])
        knots = np.linspace(t0, t1, max(2, math.ceil((t1 - t0) / GRAVITY_KNOT_SPACING_S)) + 1)
        trajectory.ConcatenateInTime(
            PiecewisePolynomial.CubicWithContinuousSecondDerivatives(knots, torques(knots), zero, zero))
    trajectory.ConcatenateInTime(
        PiecewisePolynomial.ZeroOrderHold([last, plan.end_s], np.hstack([torques(np.array([last]))] * 2)))
    return trajectory


def add_joint_torque_controller(builder: DiagramBuilder, adonis: Adonis, task: Task,
                                config: JointTorqueConfig) -> ControllerPorts:
    """Plans the dance, adds the spline source, the PD servos and the subtask clock; wires the plant."""
    config.validate()
    postures = load_joint_torque_postures(config.postures_path, limits_deg=model_limits_deg(adonis))
    plan = make_joint_torque_plan(task, postures, lead_in_s=config.lead_in_s, settle_s=config.settle_s)
    q_d = plan.trajectory()
    source = builder.AddNamedSystem("posture_spline", TrajectorySource(q_d, output_derivative_order=1))
    gravity = None
    if config.gravity_compensation == "planned":
        gravity = builder.AddNamedSystem("planned_gravity_torque", TrajectorySource(
            planned_gravity_trajectory(adonis, plan))).get_output_port()
    elif config.gravity_compensation == "none":
        gravity = builder.AddNamedSystem("no_gravity_torque", ConstantVectorSource(np.zeros(NUM_DOF))).get_output_port()
    servo = add_gravity_compensated_pd(builder, adonis, config.gains, name="joint_pd", gravity=gravity)
    builder.Connect(source.get_output_port(), servo.desired_state)
    builder.Connect(servo.actuation, adonis.plant.get_actuation_input_port())
    schedule = subtask_schedule(plan.timings, plan.end_s, adonis.plant.time_step())
    clock = builder.AddNamedSystem("subtask_clock", TrajectorySource(schedule))
    return ControllerPorts(active_subtask=clock.get_output_port(), end_s=plan.end_s)
