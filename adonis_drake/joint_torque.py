"""The joint-space PD torque controller of paper Section 6, built only from Drake's C++ systems.

T = kp (theta_d - theta) + kd (theta_dot_d - theta_dot) + g(theta) on every joint, with theta_d
from a C2 spline through key postures (`plan.py`) fed by a `TrajectorySource` that also outputs
its derivative. Choice: the gravity term covers every joint, arms included (the paper's servos
balance only the waist and neck explicitly); without it the arms would sag ~4 deg under these
gains and the palm targets would be missed or need much stiffer (and jerkier) servos.
"""

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource

from adonis_drake.model import Adonis
from adonis_drake.plan import (
    DEFAULT_POSTURES_PATH,
    load_joint_torque_postures,
    make_joint_torque_plan,
    subtask_schedule,
)
from adonis_drake.ports import ControllerPorts
from adonis_drake.servos import PdGains, add_gravity_compensated_pd
from adonis_drake.tasks import Task, model_limits_deg


@dataclass
class JointTorqueConfig:
    """Configuration of the joint-torque controller."""

    gains: PdGains = field(default_factory=PdGains)  # per-joint PD gains, constant through the dance
    postures_path: str = str(DEFAULT_POSTURES_PATH)  # key-posture file
    lead_in_s: float = 0.25  # rest at the neutral posture before subtask 1, s
    settle_s: float = 0.5  # rest after the last subtask, s


def add_joint_torque_controller(builder: DiagramBuilder, adonis: Adonis, task: Task,
                                config: JointTorqueConfig) -> ControllerPorts:
    """Plans the dance, adds the spline source, the PD servos and the subtask clock; wires the plant."""
    postures = load_joint_torque_postures(config.postures_path, limits_deg=model_limits_deg(adonis))
    plan = make_joint_torque_plan(task, postures, lead_in_s=config.lead_in_s, settle_s=config.settle_s)
    source = builder.AddNamedSystem("posture_spline", TrajectorySource(plan.trajectory(), output_derivative_order=1))
    servo = add_gravity_compensated_pd(builder, adonis, config.gains, name="joint_pd")
    builder.Connect(source.get_output_port(), servo.desired_state)
    builder.Connect(servo.actuation, adonis.plant.get_actuation_input_port())
    schedule = subtask_schedule(plan.timings, plan.end_s, adonis.plant.time_step())
    clock = builder.AddNamedSystem("subtask_clock", TrajectorySource(schedule))
    return ControllerPorts(active_subtask=clock.get_output_port(), end_s=plan.end_s)
