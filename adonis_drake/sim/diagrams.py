"""Diagram builders: one function per diagram, every system named, the diagram named."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from adonis_drake.controllers.servos import PdGains, add_joint_pd
from adonis_drake.model import DEFAULT_TIME_STEP_S, NUM_DOF, add_adonis
from adonis_drake.sim.contact import add_contact_meter
from adonis_drake.sim.scenario import Scenario
from adonis_drake.sim.simulate import DiagramHandles
from adonis_drake.tasks import Task, load_task


def make_hold_diagram(*, duration_s: float = 2.0, q_hold: np.ndarray | None = None,
                      gains: PdGains | None = None, time_step: float = DEFAULT_TIME_STEP_S) -> DiagramHandles:
    """Adonis holding a posture (default neutral) under gravity-compensated joint PD."""
    builder = DiagramBuilder()
    gains = gains or PdGains()
    adonis = add_adonis(builder, time_step=time_step, servo_damping=gains.vectors()[1])
    q_hold = np.zeros(NUM_DOF) if q_hold is None else np.asarray(q_hold, dtype=float)
    pd = add_joint_pd(builder, adonis, gains, name="hold_pd", gravity="measured")
    desired = builder.AddNamedSystem("hold_posture", ConstantVectorSource(np.concatenate([q_hold, np.zeros(NUM_DOF)])))
    builder.Connect(desired.get_output_port(), pd.GetInputPort("desired_state"))
    builder.Connect(pd.GetOutputPort("actuation"), adonis.plant.get_actuation_input_port())
    state_logger = LogVectorOutput(adonis.plant.get_state_output_port(), builder, publish_period=time_step)
    state_logger.set_name("state_logger")
    diagram = builder.Build()
    diagram.set_name("hold_posture")
    return DiagramHandles(diagram=diagram, adonis=adonis, state_logger=state_logger,
                          duration_s=duration_s, controller="hold")


def make_macarena_diagram(scenario: Scenario, task: Task | None = None) -> DiagramHandles:
    """Adonis, the scenario's controller performing the dance (`task`, or the scenario's dance file),
    and loggers of the state, the active subtask and the controller's signals; the diagram is named
    after the controller."""
    entry = scenario.entry
    task = task if task is not None else load_task(scenario.dance_path)
    builder = DiagramBuilder()
    time_step = scenario.plant.time_step_s
    adonis = add_adonis(builder, time_step=time_step, self_contact=scenario.plant.self_contact,
                        servo_damping=entry.servo_gains(scenario.controller).vectors()[1])
    ports = entry.add_to_builder(builder, adonis, task, scenario.controller)

    def logger(port, name):
        sink = LogVectorOutput(port, builder, publish_period=time_step)
        sink.set_name(name)
        return sink

    state_logger = logger(adonis.plant.get_state_output_port(), "state_logger")
    subtask_logger = logger(ports.active_subtask, "subtask_logger")
    extra = {key: (logger(port, f"{key}_logger"), columns) for key, (port, columns) in ports.logged.items()}
    if scenario.plant.self_contact:  # the touches: each pair's normal force and penetration
        port, columns = add_contact_meter(builder, adonis)
        extra["contact"] = (logger(port, "contact_logger"), columns)
    diagram = builder.Build()
    diagram.set_name(f"{entry.stem}_macarena")
    return DiagramHandles(diagram=diagram, adonis=adonis, state_logger=state_logger, subtask_logger=subtask_logger,
                          extra_loggers=extra, duration_s=ports.end_s,
                          controller=entry.name, stop_time=ports.stop_time, final_targets_W=ports.final_targets_W,
                          not_applicable=list(ports.not_applicable),
                          controls_palm_orientation=ports.controls_palm_orientation,
                          via_points_W=dict(ports.via_points_W))
