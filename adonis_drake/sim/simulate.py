"""Runs a built diagram to the end (or to a clear failure) and returns a `RunLog`.

A `Simulator` monitor, called after every plant step, ends the run at the dance's end and stops it on
divergence; the loggers' data then become the `RunLog` the evaluation reads.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Context, Diagram, EventStatus
from pydrake.systems.primitives import VectorLogSink

from adonis_drake.errors import AdonisError
from adonis_drake.evaluation.run_log import RunLog
from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, Adonis

if TYPE_CHECKING:  # pandas takes ~0.25 s to import: building and running a diagram do not need it
    pass


@dataclass
class DiagramHandles:
    """A built diagram with the handles a run needs."""

    diagram: Diagram
    adonis: Adonis
    state_logger: VectorLogSink  # the plant state [q; v] every time step
    subtask_logger: VectorLogSink | None = None  # active subtask (0 before the first)
    # Extra loggers, e.g. equilibrium points: name -> (logger, one column name per element).
    extra_loggers: dict[str, tuple[VectorLogSink, list[str]]] = field(default_factory=dict)
    duration_s: float = 0.0  # the longest the run may take, s
    controller: str = ""
    stop_time: Callable[[Context], float | None] | None = None  # earlier end, for feedback-timed runs
    # Where each subtask's moving palm must end (the force field's final EPs), by subtask id;
    # None for controllers judged against the dance file's goals.
    final_targets_W: dict[int, dict[str, np.ndarray]] | None = None
    not_applicable: list[int] = field(default_factory=list)  # subtasks this controller cannot do
    controls_palm_orientation: bool = True  # see ControllerPorts
    via_points_W: dict[int, np.ndarray] = field(default_factory=dict)  # see ControllerPorts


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


def _where_it_ended(log: RunLog) -> dict:
    """When and in which subtask a log ends, for the message and the partial folder's manifest."""
    n = len(log.time_s)
    return {"ended_at_s": float(log.time_s[-1]) if n else 0.0, "subtask": int(log.subtask[-1]) if n else 0,
            "log_rows": n}


class SimulationDivergedError(AdonisError, RuntimeError):
    """The state became NaN or a joint speed passed its bound; the log up to then is kept."""

    def __init__(self, message: str, log: RunLog):
        super().__init__(message)
        self.log = log
        self.manifest_fields = _where_it_ended(log)


class Terminated(KeyboardInterrupt):  # noqa: N818 (a signal, like KeyboardInterrupt)
    """SIGTERM, raised in the main thread by the handler `interrupted_once` installs."""


@contextlib.contextmanager
def interrupted_once():
    """While inside, the first Ctrl-C or SIGTERM interrupts the work (KeyboardInterrupt; Terminated
    for SIGTERM) and what was computed is then saved; a signal after it is reported and ignored, so
    it cannot cut that save short (SIGKILL still ends the process at once). A Ctrl-C the process was
    started ignoring (a background job) stays ignored. The previous handlers are restored on leaving;
    only the main thread may set them."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    first: list[int] = []

    def handler(signum, frame):
        name = signal.Signals(signum).name
        if first:
            print(f"adonis-drake: {name} ignored: saving what was computed before stopping", file=sys.stderr)
            return
        first.append(signum)
        raise Terminated("terminated (SIGTERM)") if signum == signal.SIGTERM else KeyboardInterrupt()

    previous = {signal.SIGTERM: signal.signal(signal.SIGTERM, handler)}
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        for signum, before in previous.items():
            signal.signal(signum, before)


class KeyboardInterruptWithLog(KeyboardInterrupt):  # noqa: N818 (an interrupt, not an error)
    """Ctrl-C or SIGTERM during a run; carries what was logged so far."""

    def __init__(self, log: RunLog, signal_name: str = "Ctrl-C (SIGINT)"):
        self.log = log
        self.manifest_fields = dict(_where_it_ended(log), signal=signal_name)
        t, subtask = self.manifest_fields["ended_at_s"], self.manifest_fields["subtask"]
        super().__init__(f"interrupted by {signal_name} at t = {t:.3f} s (subtask {subtask})")


# A joint speed above this (rad/s) means the simulation has blown up: human joints peak near
# 20-30 rad/s, and the Macarena runs here stay below 10.
MAX_JOINT_SPEED_RAD_S = 40.0


# How often (simulated s) the monitor looks at the state and the controller: a diverging joint
# passes 40 rad/s within a few steps of going unstable, and the check costs a few microseconds.
MONITOR_CHECK_S = 0.01


class RunMonitor:
    """The Simulator's monitor, called after every step. Every MONITOR_CHECK_S it stops the run on
    a non-finite state or a runaway joint speed (Failed), reads a feedback-timed controller's stop
    time once it is known, and moves the progress bar; at every step it ends the run when the stop
    time is reached (ReachedTermination)."""

    def __init__(self, handles: DiagramHandles, bar=None):
        self._handles = handles
        self._plant = handles.adonis.plant
        self._plant_context = None
        self._half_step = 0.5 * self._plant.time_step()
        self._bar = bar
        self._next_check_s = 0.0
        self._shown_s = 0.0
        self._stop_s = float("inf")
        self._ok = EventStatus.Succeeded()
        self.failure: str | None = None

    def __call__(self, context: Context) -> EventStatus:
        t = context.get_time()
        if t >= self._stop_s - self._half_step:
            return EventStatus.ReachedTermination(self._handles.diagram, "the dance is over")
        if t < self._next_check_s:
            return self._ok
        self._next_check_s = t + MONITOR_CHECK_S - self._half_step
        if self._plant_context is None:
            self._plant_context = self._plant.GetMyContextFromRoot(context)
        v = self._plant.GetVelocities(self._plant_context)
        if not float(np.max(np.abs(v))) < MAX_JOINT_SPEED_RAD_S:  # also catches NaN
            self.failure = self._describe(v, t)
            return EventStatus.Failed(self._handles.diagram, self.failure)
        if self._handles.stop_time is not None and self._stop_s == float("inf"):
            stop = self._handles.stop_time(context)
            if stop is not None:
                self._stop_s = stop
        if self._bar is not None and t - self._shown_s >= 0.1:
            self._bar.update(t - self._shown_s)
            self._shown_s = t
        return self._ok

    def _describe(self, v: np.ndarray, t: float) -> str:
        q = self._plant.GetPositions(self._plant_context)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return f"state is not finite at t = {t:.3f} s"
        i = int(np.argmax(np.abs(v)))
        return f"joint {JOINT_NAMES[i]} speed {v[i]:.1f} rad/s exceeds {MAX_JOINT_SPEED_RAD_S:g} rad/s at t = {t:.3f} s"


def make_simulator(handles: DiagramHandles, *, q0: np.ndarray | None = None, bar=None) -> tuple[Simulator, RunMonitor]:
    """A Simulator of `handles.diagram` from q0 (default zero), initialized, with its monitor."""
    simulator = Simulator(handles.diagram)
    if q0 is not None:
        plant = handles.adonis.plant
        plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), q0)
    monitor = RunMonitor(handles, bar)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    return simulator, monitor


def run(handles: DiagramHandles, *, q0: np.ndarray | None = None, progress: bool | None = None) -> RunLog:
    """Simulates `handles.diagram` from q0 (default zero) until its controller ends the dance or
    `handles.duration_s` has passed; a progress bar shows on a terminal. Divergence raises
    SimulationDivergedError and Ctrl-C KeyboardInterruptWithLog, both carrying the log so far."""
    show = sys.stderr.isatty() if progress is None else progress
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=round(handles.duration_s, 3), desc=handles.controller or "simulate", unit="sim s",
                   leave=False, bar_format="{l_bar}{bar}| {n:.1f} sim s [{elapsed}]")
    simulator, monitor = make_simulator(handles, q0=q0, bar=bar)
    context = simulator.get_context()
    start = time.perf_counter()
    failure, interrupted = None, None
    try:
        simulator.AdvanceTo(handles.duration_s)
    except KeyboardInterrupt as e:
        interrupted = "SIGTERM" if isinstance(e, Terminated) else "Ctrl-C (SIGINT)"
    except RuntimeError as e:  # the monitor's verdict, or e.g. a solver failure inside the plant step
        failure = monitor.failure or f"simulation failed at t = {context.get_time():.3f} s: {e}"
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    log = collect_log(handles, context, wall)
    if interrupted:
        raise KeyboardInterruptWithLog(log, interrupted)
    if failure:
        subtask = int(log.subtask[-1]) if len(log.subtask) else 0
        raise SimulationDivergedError(f"{failure} (subtask {subtask})", log)
    return log


def collect_log(handles: DiagramHandles, context, wall_time_s: float) -> RunLog:
    """Reads the loggers out of `context` into a RunLog."""
    state = handles.state_logger.FindLog(context)
    time_s = state.sample_times().copy()
    x = state.data().T.copy()
    n = len(time_s)
    subtask = np.zeros(n, dtype=int)
    if handles.subtask_logger is not None:
        sub = handles.subtask_logger.FindLog(context).data()[0, :n]
        subtask[: len(sub)] = np.rint(sub).astype(int)
    extra = {key: logger.FindLog(context).data().T[:n].copy() for key, (logger, _) in handles.extra_loggers.items()}
    columns = {key: list(names) for key, (_, names) in handles.extra_loggers.items()}
    q, v = x[:, :NUM_DOF], x[:, NUM_DOF:]
    p_W, v_W = palm_kinematics(handles.adonis, q, v)
    return RunLog(time_s=time_s, q=q, v=v, subtask=subtask, p_W_palm=p_W, v_W_palm=v_W,
                  extra=extra, extra_columns=columns, controller=handles.controller, wall_time_s=wall_time_s)
