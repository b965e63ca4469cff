"""Wires the force-field controller into a diagram: the `force_field` system (the field at its
reflex rate), the servos, the plant."""

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from adonis_drake.controllers.force_field.config import ForceFieldConfig
from adonis_drake.controllers.force_field.sequencer import Sequencer
from adonis_drake.controllers.force_field.system import ForceFieldSystem
from adonis_drake.controllers.plan import key_postures
from adonis_drake.controllers.ports import ControllerPorts
from adonis_drake.controllers.servos import add_joint_pd, check_gains, joint_type
from adonis_drake.model import HANDS, JOINT_NAMES, Adonis, positions_from_mapping
from adonis_drake.planning.field_control_points import (
    ForceFieldControlPoints,
    control_points_from_postures,
    load_control_points,
)
from adonis_drake.planning.field_plan import ForceFieldPlan, make_force_field_plan
from adonis_drake.tasks import Task

EP_COLUMNS = [f"{hand}_ep_{axis}" for hand in HANDS for axis in "xyz"]


def reads_ik_plan(config: ForceFieldConfig) -> bool:
    """Whether the control points come from key postures planned by IK from the dance."""
    return not config.control_points_path and not config.postures_path


def control_points(config: ForceFieldConfig, adonis: Adonis, task: Task) -> ForceFieldControlPoints:
    """The control points the field runs: the override file, or derived from the key postures (the
    IK plan, or the posture file that overrides it)."""
    if config.control_points_path:
        return load_control_points(config.control_points_path)
    return control_points_from_postures(task, key_postures(config.postures_path, adonis, task), adonis,
                                        orientation=config.orientation_fields)


def validate(config: ForceFieldConfig, adonis: Adonis, task: Task | None = None) -> None:
    """Every setting, before anything is built: values, rate against the plant step, servo gains,
    and (with the dance) its control points. The last point of every subtask is the dance's goal by
    construction (the loader refuses any other kind), so the field's final target reaches it exactly."""
    config.validate()
    config.field_period_s(adonis.plant.time_step())
    check_gains(config.servo_gains_in_force(), adonis, None, "servo_gains")
    if task is not None:
        plan(config, adonis, task)


def plan(config: ForceFieldConfig, adonis: Adonis, task: Task) -> ForceFieldPlan:
    """The control points resolved in the world (with palm orientations in orientation mode), and
    the rhythm of any oscillating subtask from the key postures."""
    postures = None if config.control_points_path else key_postures(config.postures_path, adonis, task)
    return make_force_field_plan(task, control_points(config, adonis, task), adonis,
                                 config.control_points_path or None, orientation=config.orientation_fields,
                                 postures=postures, trajectory=config.ep_motion == "trajectory",
                                 palm_pace=config.ep_pace == "palm")


def add_force_field_controller(builder: DiagramBuilder, adonis: Adonis, task: Task,
                               config: ForceFieldConfig) -> ControllerPorts:
    """Adds the field (forces at the palms and elbows; torques at the palms in orientation mode)
    and the gravity-compensated servos (waist, neck, humeral rotation, and in paper mode the
    wrists), both fed from and feeding the plant."""
    validate(config, adonis)
    plant = adonis.plant
    field_plan = plan(config, adonis, task)
    q_set = positions_from_mapping({n: config.servo_setpoint_deg.get(joint_type(n), 0.0) for n in JOINT_NAMES},
                                   degrees=True)
    sequencer = Sequencer(field_plan, config, q_set)
    controller = builder.AddNamedSystem(
        "force_field", ForceFieldSystem(adonis, sequencer, config.field_period_s(plant.time_step())))
    builder.Connect(plant.get_state_output_port(), controller.GetInputPort("plant_state"))
    builder.Connect(controller.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    # The servos' command [q_d; v_d; g] comes from the field's thought (gravity too: Drake's inverse
    # dynamics at every plant step was a tenth of the dance's time, docs/performance.md).
    servo = add_joint_pd(builder, adonis, config.servo_gains_in_force(), name="servo", gravity="command")
    builder.Connect(controller.GetOutputPort("servo_command"), servo.GetInputPort("command"))
    builder.Connect(servo.GetOutputPort("actuation"), plant.get_actuation_input_port())
    return ControllerPorts(
        active_subtask=controller.GetOutputPort("active_subtask"),
        end_s=sequencer.max_duration_s(plant.time_step()),
        logged={"equilibrium_points": (controller.GetOutputPort("equilibrium_points"), EP_COLUMNS),
                "control_point": (controller.GetOutputPort("control_point"), ["control_point"])},
        stop_time=controller.stop_time,
        final_targets_W={s.id: {t.hand: np.array(t.points_W[-1]) for t in s.tracks()} for s in field_plan.subtasks},
        not_applicable=field_plan.not_applicable,
        via_points_W={s.id: np.array(s.via_points_W).reshape(-1, 3) for s in field_plan.subtasks
                      if s.via_points_W is not None},
        controls_palm_orientation=config.orientation_fields)
