"""The shape every controller hands back to the diagram builder."""

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Context, OutputPort
from pydrake.trajectories import Trajectory


@dataclass
class ControllerPorts:
    """What a controller's `add_*_controller` returns."""

    active_subtask: OutputPort  # 1-vector: the subtask id (0 before the first and after the last)
    end_s: float  # when the simulation should stop at the latest, s
    # Extra signals to log: name -> (port, one column name per element; None = not a log column).
    logged: dict[str, tuple[OutputPort, list[str | None]]] = field(default_factory=dict)
    # When the active subtask is also an element of a logged port: (name in `logged`, element).
    # Its logger then records it too, and no logger of its own is added (each costs ~3% of a step).
    subtask_logged_as: tuple[str, int] | None = None
    # When the active subtask is a function of time alone (the joint-torque plan): that function,
    # the same trajectory the active_subtask port plays. The log evaluates it at the logged times
    # instead of logging the port every step.
    subtask_schedule: Trajectory | None = None
    # For feedback-timed controllers: the time the run may stop (None while still dancing).
    stop_time: Callable[[Context], float | None] | None = None
    # For controllers judged by their own end points (the force field): final palm target by subtask.
    final_targets_W: dict[int, np.ndarray] | None = None
    not_applicable: list[int] = field(default_factory=list)  # subtasks the controller cannot do
