"""Wires the operational-space controller into a diagram: the plan's motion, the `operational_space`
system (the law at its reflex rate), the trunk's servos, the plant."""

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from adonis_drake.controllers.operational_space.config import OperationalSpaceConfig
from adonis_drake.controllers.operational_space.system import OperationalSpaceSystem
from adonis_drake.controllers.plan import key_postures, plan_settings, planned_via_points_W
from adonis_drake.controllers.ports import ControllerPorts, add_trajectory_source
from adonis_drake.controllers.servos import add_joint_pd, check_gains
from adonis_drake.model import Adonis
from adonis_drake.planning.cartesian_paths import cartesian_postures
from adonis_drake.planning.key_postures import JointTorquePlan, make_joint_torque_plan, subtask_schedule
from adonis_drake.tasks import Task


def reads_ik_plan(config: OperationalSpaceConfig) -> bool:
    """Whether the plan comes from the dance by IK (not from a posture file)."""
    return not config.postures_path


def validate(config: OperationalSpaceConfig, adonis: Adonis, task: Task | None = None) -> None:
    """Every setting, before anything is built (and with the dance, its plan)."""
    config.validate()
    config.control_period_s(adonis.plant.time_step())
    check_gains(config.servo_gains, adonis, None, "servo_gains")
    if task is not None:
        plans(config, adonis, task)


def plans(config: OperationalSpaceConfig, adonis: Adonis, task: Task) -> tuple[JointTorquePlan, JointTorquePlan]:
    """(the plan the palms follow, the joint-space plan whose vias are the via-point bound's): the
    IK plan timed at a minimum-jerk pace, with `path: cartesian` each palm on the minimum-jerk path
    through the same via palms."""
    postures = key_postures(config.postures_path, adonis, task)
    timing = dict(lead_in_s=config.lead_in_s, settle_s=config.settle_s, postures_path=config.postures_path or None,
                  time_scaling="minimum_jerk")
    joint_plan = make_joint_torque_plan(task, postures, **timing)
    if config.path == "joint":
        return joint_plan, joint_plan
    return make_joint_torque_plan(task, cartesian_postures(task, postures, plan_settings()), **timing), joint_plan


def add_operational_space_controller(builder: DiagramBuilder, adonis: Adonis, task: Task,
                                     config: OperationalSpaceConfig) -> ControllerPorts:
    """Adds the plan's motion, the law, the waist and neck servos (with the law's gravity
    feedforward) and the subtask schedule."""
    validate(config, adonis)
    plant = adonis.plant
    plan, joint_plan = plans(config, adonis, task)
    motion = add_trajectory_source(builder, "desired_motion", plan.trajectory(), "desired_motion",
                                   output_derivative_order=2)
    posture = add_trajectory_source(builder, "desired_posture", plan.trajectory(), "desired_state",
                                    output_derivative_order=1)
    law = builder.AddNamedSystem("operational_space",
                                 OperationalSpaceSystem(adonis, config, config.control_period_s(plant.time_step())))
    builder.Connect(plant.get_state_output_port(), law.GetInputPort("plant_state"))
    builder.Connect(motion.get_output_port(), law.GetInputPort("desired_motion"))
    servo = add_joint_pd(builder, adonis, config.servo_gains, name="trunk_servo", gravity="input")
    builder.Connect(posture.get_output_port(), servo.GetInputPort("desired_state"))
    builder.Connect(law.GetOutputPort("feedforward_torque"), servo.GetInputPort("feedforward_torque"))
    builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
    schedule = add_trajectory_source(builder, "subtask_schedule",
                                     subtask_schedule(plan.timings, plan.end_s, plant.time_step()), "active_subtask")
    return ControllerPorts(active_subtask=schedule.GetOutputPort("active_subtask"), end_s=plan.end_s,
                           via_points_W=planned_via_points_W(adonis, task, joint_plan),
                           final_targets_W=palm_targets_W(adonis, task, joint_plan))


def palm_targets_W(adonis: Adonis, task: Task, plan: JointTorquePlan) -> dict[int, dict[str, np.ndarray]]:
    """Each subtask's palm targets, world frame: the palms of the plan's goal posture (forward
    kinematics). A controller of the palms is judged at them, a joint-space goal included (its
    palm normal is judged too, where the dance names one)."""
    context = adonis.plant.CreateDefaultContext()
    out = {}
    for s, knots in zip(task.subtasks, plan.segment_knots, strict=True):
        adonis.plant.SetPositions(context, knots[:, -1])
        out[s.id] = {hand: adonis.palm_frame(hand).CalcPoseInWorld(context).translation().copy()
                     for hand, _ in s.hand_goals()}
    return out
