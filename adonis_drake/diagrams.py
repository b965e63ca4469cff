"""Diagram builders: one function per diagram, every system named, the diagram named."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from adonis_drake.model import DEFAULT_TIME_STEP_S, NUM_DOF, add_adonis
from adonis_drake.playback import add_recording_visualizer
from adonis_drake.servos import PdGains, add_gravity_compensated_pd
from adonis_drake.simulate import DiagramHandles


def make_hold_diagram(*, duration_s: float = 2.0, q_hold: np.ndarray | None = None,
                      gains: PdGains | None = None, time_step: float = DEFAULT_TIME_STEP_S,
                      meshcat: Meshcat | None = None) -> DiagramHandles:
    """Adonis holding a posture (default neutral) under gravity-compensated joint PD."""
    builder = DiagramBuilder()
    adonis = add_adonis(builder, time_step=time_step)
    q_hold = np.zeros(NUM_DOF) if q_hold is None else np.asarray(q_hold, dtype=float)
    servo = add_gravity_compensated_pd(builder, adonis, gains or PdGains(), name="hold_pd")
    desired = builder.AddNamedSystem("hold_posture", ConstantVectorSource(np.concatenate([q_hold, np.zeros(NUM_DOF)])))
    builder.Connect(desired.get_output_port(), servo.desired_state)
    builder.Connect(servo.actuation, adonis.plant.get_actuation_input_port())
    state_logger = LogVectorOutput(adonis.plant.get_state_output_port(), builder, publish_period=time_step)
    state_logger.set_name("state_logger")
    visualizer = add_recording_visualizer(builder, adonis, meshcat) if meshcat is not None else None
    diagram = builder.Build()
    diagram.set_name("hold_posture")
    return DiagramHandles(diagram=diagram, adonis=adonis, state_logger=state_logger, visualizer=visualizer,
                          meshcat=meshcat, duration_s=duration_s, controller="hold")


CONTROLLERS = ("joint-torque", "force-field")


# Choice: as in the paper ("no collision detection, with itself or its environment"), Adonis's
# body parts exert no contact forces on each other by default. A hand that strays into the torso
# then really goes in, and the clearance figure (signed distance, measured on the side) reports
# it, rather than contact forces hiding a bad plan.
DEFAULT_SELF_CONTACT = False


def make_macarena_diagram(controller: str, task, config=None, *, time_step: float = DEFAULT_TIME_STEP_S,
                          meshcat: Meshcat | None = None, self_contact: bool = DEFAULT_SELF_CONTACT) -> DiagramHandles:
    """Adonis, one controller performing `task`, loggers of the state and active subtask, and
    (when `meshcat` is given) a recording visualizer; the diagram is named after the controller."""
    builder = DiagramBuilder()
    adonis = add_adonis(builder, time_step=time_step, self_contact=self_contact)
    if controller == "joint-torque":
        from adonis_drake.joint_torque import JointTorqueConfig, add_joint_torque_controller

        ports = add_joint_torque_controller(builder, adonis, task, config or JointTorqueConfig())
        name = "joint_torque_macarena"
    elif controller == "force-field":
        from adonis_drake.force_field import ForceFieldConfig, add_force_field_controller

        ports = add_force_field_controller(builder, adonis, task, config or ForceFieldConfig())
        name = "force_field_macarena"
    else:
        raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")
    state_logger = LogVectorOutput(adonis.plant.get_state_output_port(), builder, publish_period=time_step)
    state_logger.set_name("state_logger")
    extra = {}
    for key, (port, columns) in ports.logged.items():
        extra[key] = (LogVectorOutput(port, builder, publish_period=time_step), columns)
        extra[key][0].set_name(f"{key}_logger")
    subtask_logger, subtask_row = None, 0
    if ports.subtask_logged_as is not None:
        key, subtask_row = ports.subtask_logged_as
        subtask_logger = extra[key][0]
    elif ports.subtask_schedule is None:
        subtask_logger = LogVectorOutput(ports.active_subtask, builder, publish_period=time_step)
        subtask_logger.set_name("subtask_logger")
    visualizer = add_recording_visualizer(builder, adonis, meshcat) if meshcat is not None else None
    diagram = builder.Build()
    diagram.set_name(name)
    return DiagramHandles(diagram=diagram, adonis=adonis, state_logger=state_logger, subtask_logger=subtask_logger,
                          subtask_row=subtask_row, subtask_schedule=ports.subtask_schedule,
                          extra_loggers=extra, visualizer=visualizer, meshcat=meshcat, duration_s=ports.end_s,
                          controller=controller, stop_time=ports.stop_time, final_targets_W=ports.final_targets_W,
                          not_applicable=list(ports.not_applicable))
