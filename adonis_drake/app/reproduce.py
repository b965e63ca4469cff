"""The main job: every registered controller dances the Macarena (its default scenario and its
variants, e.g. the force field in orientation mode); Figure 3 is recomputed beside the paper's.

Writes one folder (default results/latest/) with a run folder per standard run, figure3.csv/.md,
claims.md, the plots, a filmstrip of each run's end poses and one Meshcat playback of all
the runs side by side.
"""

import ctypes
import dataclasses
import multiprocessing
import os
import pathlib
import shutil
import signal
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from adonis_drake.app.files import provenance, write_csv_atomic, write_text_atomic
from adonis_drake.app.reuse import code_hash, keep_run, why_not_kept
from adonis_drake.app.run_folder import StagedRunFolder, early_end_status, read_manifest, update_manifest
from adonis_drake.app.runs import RunResult, input_hash, read_run_folder, run_into_folder
from adonis_drake.controllers.registry import CONTROLLERS
from adonis_drake.errors import AdonisError
from adonis_drake.model import JOINT_NAMES, LANDMARK_NAMES, make_adonis_diagram
from adonis_drake.reporting.figure3 import Claim, OurColumn, figure3_report
from adonis_drake.reporting.filmstrip import PICTURE_PX, PoseRenderer, write_filmstrip
from adonis_drake.reporting.plots import plot_jerk, plot_joint_angles, plot_palm_paths, plot_speed_profiles
from adonis_drake.reporting.summary import format_ending, format_reproduction
from adonis_drake.sim.playback import playback_html
from adonis_drake.sim.scenario import (
    Scenario,
    load_scenario,
    run_stem,
    standard_runs,
    touch_runs,
    validate_scenario,
)
from adonis_drake.tasks import Task, TaskError


@dataclass
class Reproduction:
    """What `reproduce` made."""

    out: pathlib.Path
    runs: dict[str, RunResult]  # by run label (sim.scenario.standard_runs: controller name, or name-variant)
    figure3: pd.DataFrame
    claims: list[Claim]
    wall_s: float


def landmark_positions_W() -> dict[str, np.ndarray]:
    """World positions of the body landmarks at the neutral posture, for the plots."""
    _, adonis = make_adonis_diagram()
    context = adonis.plant.CreateDefaultContext()
    return {name: adonis.landmark_frame(name).CalcPoseInWorld(context).translation() for name in LANDMARK_NAMES}


def reproduce(out: pathlib.Path | str = "results/latest", *, force: bool = False, playback: bool = True,
              progress: bool | None = None, jobs: int | None = None, rerun: bool = False,
              touch: bool = False) -> Reproduction:
    """Runs every standard scenario (scenarios/macarena_<controller>[_<variant>].yaml), or with
    `touch` the paper's controllers with and without touches (`touch_runs`), and writes the
    reproduction folder, as one transaction (see `run_folder`): every scenario is validated
    first, and the folder appears only when all of it is written. The runs are independent and
    go `jobs` at a time (default: one per core), each in its own process (`run_standard_runs`).

    Replacing a reproduction (`force`), a run whose inputs, code and versions are those of its
    run there is kept instead of simulated again (`reuse`; the same bits), unless `rerun`."""
    start = time.perf_counter()
    standard = touch_runs() if touch else standard_runs()
    scenarios = {label: load_scenario(path) for label, (_, path) in standard.items()}
    tasks = {label: validate_scenario(scenario, standard[label][1]) for label, scenario in scenarios.items()}
    check_same_subtasks(tasks, scenarios)
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs: expected at least 1 run at a time, got {jobs}")
    cores = min(len(standard), jobs or _cores())
    code = code_hash()
    with StagedRunFolder(out, force=force) as staging:
        previous = staging.target  # a complete reproduction there, or nothing
        task = next(iter(tasks.values()))  # the subtasks every run dances (checked above), for the plots
        standard_jobs, kept, simulated = [], {}, {}
        for label, (_, path) in standard.items():
            scenario = scenarios[label]  # its playback is the reproduction's, drawn from all the logs below
            scenario = dataclasses.replace(scenario, output=dataclasses.replace(scenario.output, playback=False))
            run_folder = staging.path / run_stem(label)
            reason = "--rerun" if rerun else why_not_kept(previous / run_stem(label), input_hash(scenario), code)
            if reason is None:
                keep_run(previous / run_stem(label), run_folder)
                kept[label] = read_run_folder(run_folder)
                _keep_filmstrip(previous, staging.path, label, kept[label], tasks[label])
                print(f"{label}: kept from {previous} (its inputs, code and versions are unchanged; "
                      f"--rerun simulates it again)", flush=True)
                continue
            simulated[label] = reason
            print(f"{label}: simulating ({reason})", flush=True)
            run_folder.mkdir()
            update_manifest(run_folder, status="running")
            standard_jobs.append(StandardRun(label, scenario, tasks[label], path, staging.path, progress))
        update_manifest(staging.path, **provenance(), controllers=list(CONTROLLERS), runs=list(standard),
                        runs_kept=list(kept), runs_simulated=simulated)
        processes = max(1, min(len(standard_jobs), cores))
        if processes > 1:  # one progress bar a run would garble each other
            standard_jobs = [dataclasses.replace(job, progress=False) for job in standard_jobs]
        try:
            ran = dict(zip(simulated, run_standard_runs(standard_jobs, processes), strict=True))
        except BaseException as e:  # the runs it stopped in their workers say so too
            mark_unfinished(staging.path, simulated, e)
            raise
        runs = {label: kept[label] if label in kept else ran[label] for label in standard}
        touched = [s.id for t in tasks.values() for s in t.subtasks if s.goal.touch == "head"]
        figure3, claims, texts = figure3_report({run_stem(label): r.evaluation for label, r in runs.items()},
                                                touch_columns() if touch else figure3_columns(),
                                                head_touched=sorted(set(touched)))
        write_csv_atomic(staging.path / "figure3.csv", figure3)
        for file_name, text in texts.items():
            write_text_atomic(staging.path / file_name, text)
        logs = {name: r.frame for name, r in runs.items()}
        if playback:
            write_text_atomic(staging.path / "playback.html",
                              playback_html({run_stem(label): frame for label, frame in logs.items()}))
        first = next(iter(runs))  # the first controller's standard run
        draw_figures([
            (plot_jerk, (figure3, staging.path / "jerk_per_subtask.png")),
            (plot_palm_paths, (logs, landmark_positions_W(), staging.path / "palm_paths.png")),
            (plot_speed_profiles, (logs, {s.id: s.hand for s in task.subtasks}, staging.path / "speed_profiles.png")),
            (plot_joint_angles, (runs[first].frame, JOINT_NAMES, staging.path / f"joint_angles_{run_stem(first)}.png")),
        ], parallel=cores > 1)
        ending = format_ending({label: r.subtasks for label, r in runs.items()})
        write_text_atomic(staging.path / "ending.md", ending)
        wall = time.perf_counter() - start
        write_text_atomic(staging.path / "summary.txt", format_reproduction(figure3, claims, runs, wall) + ending)
    out = staging.target
    runs = {label: dataclasses.replace(r, out=out / run_stem(label)) for label, r in runs.items()}
    return Reproduction(out=out, runs=runs, figure3=figure3, claims=claims, wall_s=wall)


def _cores() -> int:
    """The cores this process may run on (macOS has no affinity call: all of them)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@dataclass(frozen=True)
class StandardRun:
    """One standard run of the reproduction: what its process needs to run it into its folder."""

    label: str
    scenario: Scenario
    task: Task
    scenario_path: pathlib.Path
    staging: pathlib.Path  # the reproduction's staging folder; the run's folder is inside it
    progress: bool | None

    @property
    def folder(self) -> pathlib.Path:
        return self.staging / run_stem(self.label)


def run_standard(job: StandardRun, renderer: PoseRenderer | None = None) -> RunResult:
    """Runs one standard scenario into its folder, marks the folder's status and draws its filmstrip."""
    try:
        result = run_into_folder(job.scenario, job.task, job.folder, scenario_path=job.scenario_path,
                                 progress=job.progress)
    except BaseException as e:
        status, message = early_end_status(e)
        update_manifest(job.folder, status=status, message=message, **getattr(e, "manifest_fields", {}))
        raise
    update_manifest(job.folder, status="complete")
    _draw_filmstrip(job.staging, job.label, result, job.task, renderer)
    return result


def _draw_filmstrip(folder: pathlib.Path, label: str, result: RunResult, task: Task,
                    renderer: PoseRenderer | None = None) -> None:
    title = f"{label}: the middle and the end of every subtask it performs (and where two parts came within 4 mm)"
    write_filmstrip(result.frame, task, folder / f"filmstrip_{run_stem(label)}.png", title, renderer)


def _keep_filmstrip(previous: pathlib.Path, folder: pathlib.Path, label: str, result: RunResult, task: Task) -> None:
    """A kept run's filmstrip: the one drawn from its log before, or drawn now if it is not there."""
    name = f"filmstrip_{run_stem(label)}.png"
    if (previous / name).is_file():
        shutil.copy2(previous / name, folder / name)
    else:
        _draw_filmstrip(folder, label, result, task)


def draw_figures(figures: list[tuple[Callable, tuple]], *, parallel: bool) -> None:
    """Draws each figure (a plotting function and its arguments; each writes one PNG), all at once in
    forked processes when `parallel` (they are independent, and matplotlib draws one figure at a time
    in a process; forked, the logs they plot are not copied), else one after the other.

    A figure that fails raises RuntimeError naming it (its traceback is on stderr); the processes
    ignore Ctrl-C, die with this process, and are ended when this process stops first."""
    if not parallel:
        for plot, args in figures:
            plot(*args)
        return
    fork = multiprocessing.get_context("fork")
    processes = [fork.Process(target=_draw_in_child, args=(os.getpid(), plot, args), name=plot.__name__)
                 for plot, args in figures]
    try:
        for process in processes:
            process.start()
        for process in processes:
            process.join()
    finally:
        for process in processes:
            if process.is_alive():
                process.terminate()
                process.join()
    failed = [p.name for p in processes if p.exitcode != 0]
    if failed:
        raise RuntimeError(f"drawing {', '.join(failed)} failed (its traceback is above)")


def _draw_in_child(main_pid: int, plot: Callable, args: tuple) -> None:
    _worker_start(main_pid)
    plot(*args)


def figure3_columns() -> list[OurColumn]:
    """Figure 3's columns of our runs, from the registry: each controller's default run, then its variants."""
    # A controller beyond the paper's two is said under the table.
    defaults = [OurColumn(run=entry.stem, name=entry.figure3_name, label=f"ours {entry.figure3_name}",
                          description="" if entry.in_paper else entry.description) for entry in CONTROLLERS.values()]
    return defaults + [OurColumn(run=f"{entry.stem}_{v.name}", name=f"{entry.figure3_name}_{v.name}", label=v.label,
                                 description=v.description) for entry in CONTROLLERS.values() for v in entry.variants]


def touch_columns() -> list[OurColumn]:
    """Figure 3's columns of `reproduce --touch`: each paper controller's run without and with touches."""
    columns = []
    for entry in CONTROLLERS.values():
        if entry.in_paper:
            name = entry.figure3_name
            columns += [OurColumn(run=entry.stem, name=name, label=f"ours {name}"),
                        OurColumn(run=f"{entry.stem}_touch", name=f"{name}_touch", label=f"ours {name}, touching",
                                  description=f"the {entry.name} run on the touch Macarena (tasks/macarena_touch"
                                  ".yaml: the hands land on the head, the ribs, the hips and each other), "
                                  "self-contact on")]
    return columns


def check_same_subtasks(tasks: dict[str, Task], scenarios: dict[str, Scenario]) -> None:
    """Figure 3 compares runs subtask by subtask: every run's dance must have the first's subtasks
    (ids and moving hands; their timing, targets and touches may differ, e.g. a run at the human's
    times). TaskError naming the dance otherwise."""
    first_label = next(iter(tasks))
    steps = [(s.id, s.hand) for s in tasks[first_label].subtasks]
    for label, task in tasks.items():
        if [(s.id, s.hand) for s in task.subtasks] != steps:
            raise TaskError(scenarios[label].dance_path, "steps", f"the run {label} dances other subtasks (ids or "
                            f"moving hands) than {first_label}'s {scenarios[first_label].dance_path}: Figure 3 "
                            "compares runs subtask by subtask")


def run_standard_runs(jobs: list[StandardRun], processes: int) -> list[RunResult]:
    """The runs' results in order: in this process one after the other, or on a pool of processes.

    The pool's workers are forked, so they start with this process's imports and loaded plans.
    They ignore Ctrl-C and die on SIGTERM or with this process: this process decides. When it stops
    (Ctrl-C, SIGTERM, a run that failed), leaving the pool terminates the runs still going, and
    `reproduce` marks them.
    """
    if not jobs:
        return []
    if processes == 1:
        renderer = PoseRenderer(*PICTURE_PX)
        return [run_standard(job, renderer) for job in jobs]
    # The via-point bound's optimiser, which every run's evaluation imports (~0.5 s), imported once
    # here: the forked workers share it.
    import scipy.optimize  # noqa: F401

    fork = multiprocessing.get_context("fork")
    with fork.Pool(processes, initializer=_worker_start, initargs=(os.getpid(),)) as pool:
        pending = [pool.apply_async(_run_standard_in_worker, (job,)) for job in jobs]
        return [p.get() for p in pending]


def _worker_start(main_pid: int) -> None:
    """A worker ignores Ctrl-C, dies on SIGTERM, and on Linux dies with the main process: killed
    outright, that must leave no worker running on and holding the run folder's lock (forked
    workers share its file descriptor)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform == "linux":
        pr_set_pdeathsig = 1  # prctl(2)
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGKILL)
    if os.getppid() != main_pid:  # the main process died before the line above
        os._exit(1)


def _run_standard_in_worker(job: StandardRun) -> RunResult:
    """`run_standard`, with its failure turned into an exception that pickles: our error with its
    message (exit 2, as in one process), or a bug with the worker's traceback in its message."""
    try:
        return run_standard(job)
    except AdonisError as e:
        raise AdonisError(str(e)) from None
    except Exception as e:
        raise RuntimeError(f"{job.label}, in its worker process:\n{''.join(traceback.format_exception(e))}") from None


def mark_unfinished(staging: pathlib.Path, labels, stopped_by: BaseException) -> None:
    """Marks the run folders still `running` when the reproduction stopped with `stopped_by`."""
    status, message = early_end_status(stopped_by)
    for label in labels:
        folder = staging / run_stem(label)
        if folder.is_dir() and read_manifest(folder).get("status") == "running":
            update_manifest(folder, status=status, message=f"the reproduction stopped before this run ended: {message}")
