"""Runs a built diagram to the end (or to a clear failure) and returns a `RunLog`."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pydrake.geometry import Meshcat, MeshcatVisualizer
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram
from pydrake.systems.primitives import VectorLogSink
from pydrake.trajectories import Trajectory

from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, Adonis

if TYPE_CHECKING:  # pandas takes ~0.25 s to import: building and running a diagram do not need it
    import pandas as pd


@dataclass
class DiagramHandles:
    """A built diagram with the handles a run needs."""

    diagram: Diagram
    adonis: Adonis
    state_logger: VectorLogSink  # the plant state [q; v] every time step
    subtask_logger: VectorLogSink | None = None  # active subtask (0 before the first)
    subtask_row: int = 0  # the element of subtask_logger's signal that is the active subtask
    subtask_schedule: Trajectory | None = None  # or the active subtask as a function of time
    # Extra loggers, e.g. equilibrium points: name -> (logger, one column name per element, None
    # for an element that is not a log column).
    extra_loggers: dict[str, tuple[VectorLogSink, list[str | None]]] = field(default_factory=dict)
    visualizer: MeshcatVisualizer | None = None
    meshcat: Meshcat | None = None
    duration_s: float = 0.0  # the longest the run may take, s
    controller: str = ""
    stop_time: Callable[[Context], float | None] | None = None  # earlier end, for feedback-timed runs
    # Where each subtask's moving palm must end (the force field's final EPs), by subtask id;
    # None for controllers judged against the dance file's goals.
    final_targets_W: dict[int, np.ndarray] | None = None
    not_applicable: list[int] = field(default_factory=list)  # subtasks this controller cannot do


@dataclass
class RunLog:
    """What a run produced, one sample per plant step: the input of the evaluator."""

    time_s: np.ndarray  # (N,)
    q: np.ndarray  # (N, 20) rad, JOINT_NAMES order
    v: np.ndarray  # (N, 20) rad/s
    subtask: np.ndarray  # (N,) int, 0 before the first subtask
    p_W_palm: dict[str, np.ndarray]  # hand -> (N, 3) palm centre in world, m
    v_W_palm: dict[str, np.ndarray]  # hand -> (N, 3) palm centre velocity in world, m/s
    extra: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (N, k) logged signals
    extra_columns: dict[str, list[str]] = field(default_factory=dict)
    controller: str = ""
    wall_time_s: float = 0.0

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.time_s[-1] - self.time_s[0]) / self.wall_time_s if self.wall_time_s > 0 else float("nan")

    def to_frame(self) -> pd.DataFrame:
        """The `log.csv` table: time_s, subtask, q_<joint>, v_<joint>, <hand>_palm_x/y/z, extras."""
        import pandas as pd

        data: dict[str, np.ndarray] = {"time_s": self.time_s, "subtask": self.subtask.astype(int)}
        for i, name in enumerate(JOINT_NAMES):
            data[f"q_{name}"] = self.q[:, i]
        for i, name in enumerate(JOINT_NAMES):
            data[f"v_{name}"] = self.v[:, i]
        for hand in HANDS:
            for k, axis in enumerate("xyz"):
                data[f"{hand}_palm_{axis}"] = self.p_W_palm[hand][:, k]
        for hand in HANDS:
            for k, axis in enumerate("xyz"):
                data[f"{hand}_palm_v{axis}"] = self.v_W_palm[hand][:, k]
        for key, values in self.extra.items():
            for k, column in enumerate(self.extra_columns[key]):
                data[column] = values[:, k]
        return pd.DataFrame(data)


def palm_kinematics(adonis: Adonis, q: np.ndarray, v: np.ndarray) -> tuple[dict[str, np.ndarray], dict]:
    """(p_WP, v_WP) of both palms for every row of q, v (N, 20), by forward kinematics."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    frames = {hand: adonis.palm_frame(hand) for hand in HANDS}
    p_out = {hand: np.empty((len(q), 3)) for hand in HANDS}
    v_out = {hand: np.empty((len(q), 3)) for hand in HANDS}
    for k in range(len(q)):
        plant.SetPositionsAndVelocities(context, np.concatenate([q[k], v[k]]))
        for hand, frame in frames.items():
            p_out[hand][k] = frame.CalcPoseInWorld(context).translation()
            v_out[hand][k] = frame.CalcSpatialVelocityInWorld(context).translational()
    return p_out, v_out


class SimulationDivergedError(RuntimeError):
    """The state became NaN or a joint speed passed its bound; the log up to then is kept."""

    def __init__(self, message: str, log: RunLog):
        super().__init__(message)
        self.log = log


# A joint speed above this (rad/s) means the simulation has blown up: human joints peak near
# 20-30 rad/s, and the Macarena runs here stay below 10.
MAX_JOINT_SPEED_RAD_S = 40.0


def run_end(handles: DiagramHandles, context: Context, end: float) -> float:
    """When a run that was to end at `end` ends now: earlier, on the plant's step grid, once a
    feedback-timed controller reports its stop time."""
    if handles.stop_time is not None:
        stop = handles.stop_time(context)
        if stop is not None and stop < end:
            dt = handles.adonis.plant.time_step()
            return round(stop / dt) * dt
    return end


def run(handles: DiagramHandles, *, q0: np.ndarray | None = None, progress: bool | None = None,
        check_interval_s: float = 0.1) -> RunLog:
    """Simulates `handles.diagram` from q0 (default zero) for `handles.duration_s` seconds.

    Advances in chunks of `check_interval_s` so that divergence is caught early and Ctrl-C keeps
    what has been logged; a progress bar shows on a terminal.
    """
    diagram, adonis = handles.diagram, handles.adonis
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    if q0 is not None:
        adonis.plant.SetPositions(plant_context, q0)
    simulator.Initialize()
    if handles.visualizer is not None:
        handles.visualizer.StartRecording(set_transforms_while_recording=False)
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=round(handles.duration_s, 3), desc=handles.controller or "simulate", unit="sim s",
                   leave=False, bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]")
    start = time.perf_counter()
    failure: str | None = None
    interrupted = False
    t = 0.0
    end = handles.duration_s
    try:
        while t < end - 1e-12:
            t_next = min(end, t + check_interval_s)
            simulator.AdvanceTo(t_next)
            if bar is not None:
                bar.update(t_next - t)
            t = t_next
            v = adonis.plant.GetVelocities(plant_context)
            q = adonis.plant.GetPositions(plant_context)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
                failure = f"state is not finite at t = {t:.3f} s"
            elif np.max(np.abs(v)) > MAX_JOINT_SPEED_RAD_S:
                i = int(np.argmax(np.abs(v)))
                failure = (f"joint {JOINT_NAMES[i]} speed {v[i]:.1f} rad/s exceeds "
                           f"{MAX_JOINT_SPEED_RAD_S:g} rad/s at t = {t:.3f} s")
            if failure:
                break
            end = run_end(handles, context, end)
            if bar is not None:
                bar.total = round(end, 3)
    except KeyboardInterrupt:
        interrupted = True
    except RuntimeError as e:  # e.g. a solver failure inside the plant step
        failure = f"simulation failed at t = {context.get_time():.3f} s: {e}"
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    log = collect_log(handles, context, wall)
    if interrupted:
        raise KeyboardInterruptWithLog(log)
    if failure:
        subtask = int(log.subtask[-1]) if len(log.subtask) else 0
        raise SimulationDivergedError(f"{failure} (subtask {subtask})", log)
    return log


class KeyboardInterruptWithLog(KeyboardInterrupt):  # noqa: N818 (an interrupt, not an error)
    """Ctrl-C during a run; carries what was logged so far."""

    def __init__(self, log: RunLog):
        super().__init__("interrupted")
        self.log = log


def collect_log(handles: DiagramHandles, context, wall_time_s: float) -> RunLog:
    """Reads the loggers out of `context` into a RunLog."""
    state = handles.state_logger.FindLog(context)
    time_s = state.sample_times().copy()
    x = state.data().T.copy()
    n = len(time_s)
    subtask = np.zeros(n, dtype=int)
    if handles.subtask_logger is not None:
        sub = handles.subtask_logger.FindLog(context).data()[handles.subtask_row, :n]
        subtask[: len(sub)] = np.rint(sub).astype(int)
    elif handles.subtask_schedule is not None and n:
        subtask[:] = np.rint(handles.subtask_schedule.vector_values(time_s)[0]).astype(int)
    extra, columns = {}, {}
    for key, (logger, names) in handles.extra_loggers.items():
        rows = [i for i, name in enumerate(names) if name is not None]
        extra[key] = logger.FindLog(context).data()[rows].T[:n]
        columns[key] = [names[i] for i in rows]
    q, v = x[:, :NUM_DOF], x[:, NUM_DOF:]
    p_W, v_W = palm_kinematics(handles.adonis, q, v)
    return RunLog(time_s=time_s, q=q, v=v, subtask=subtask, p_W_palm=p_W, v_W_palm=v_W,
                  extra=extra, extra_columns=columns, controller=handles.controller, wall_time_s=wall_time_s)
