"""The shape every controller hands back to the diagram builder."""

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import TrajectorySource


@dataclass
class ControllerPorts:
    """What a controller's `add_to_builder` returns; the diagram builder logs and stops by it."""

    active_subtask: OutputPort  # 1-vector: the subtask id (0 before the first and after the last)
    end_s: float  # when the simulation stops at the latest, s
    # Extra signals to log every plant step: name -> (port, one log column name per element).
    logged: dict[str, tuple[OutputPort, list[str]]] = field(default_factory=dict)
    # For feedback-timed controllers: the time the run may stop, read from a diagram context
    # (None while still dancing).
    stop_time: Callable[[Context], float | None] | None = None
    # For controllers judged by their own end points (the force field): final palm target by subtask.
    final_targets_W: dict[int, dict[str, np.ndarray]] | None = None  # subtask id -> hand -> p_W
    not_applicable: list[int] = field(default_factory=list)  # subtasks the controller cannot do
    # Whether it turns the palm to a goal's palm normal; if not, such a goal is judged on position
    # and reported as "position reached, palm not controlled".
    controls_palm_orientation: bool = True
    # The intermediate points its plan takes each subtask's moving palm through, (k, 3) world frame,
    # by subtask id (none for an oscillation): the via-point minimum-jerk bound's vias.
    via_points_W: dict[int, np.ndarray] = field(default_factory=dict)


def add_trajectory_source(builder: DiagramBuilder, name: str, trajectory, output: str, *,
                          output_derivative_order: int = 0) -> Diagram:
    """Drake's `TrajectorySource` of `trajectory` as a system `name` whose one output is named
    `output` (Drake's own is `y0`): the depth-1 diagram then names what flows, e.g. `desired_state`."""
    inner = DiagramBuilder()
    source = inner.AddNamedSystem("trajectory", TrajectorySource(trajectory,
                                                                 output_derivative_order=output_derivative_order))
    inner.ExportOutput(source.get_output_port(), output)
    diagram = inner.Build()
    diagram.set_name(name)
    return builder.AddSystem(diagram)
