"""One run end to end: scenario -> diagram -> simulation -> evaluation -> run folder.

The run folder holds `log.csv` (one row per plant step), `subtasks.csv` and `evaluation.csv` (one
row per subtask), `manifest.json` (versions, the resolved scenario, command line, input hash),
`summary.txt`, and optionally a Meshcat playback.
"""

import dataclasses
import hashlib
import json
import pathlib
from dataclasses import dataclass

import pandas as pd

from adonis_drake.app.files import write_csv_atomic, write_manifest, write_text_atomic
from adonis_drake.evaluation.goals import ClearanceMeter
from adonis_drake.evaluation.metrics import evaluate_log, subtask_windows
from adonis_drake.evaluation.tables import evaluation_table, subtask_table
from adonis_drake.model import make_adonis_diagram
from adonis_drake.reporting.summary import format_summary
from adonis_drake.sim.diagrams import make_macarena_diagram
from adonis_drake.sim.scenario import Scenario, validate_scenario
from adonis_drake.sim.simulate import KeyboardInterruptWithLog, RunLog, SimulationDivergedError, run
from adonis_drake.tasks import DEFAULT_TASK_PATH, Task, load_task

# Clearance is evaluated every this many log rows (5 ms): the arms move < 1 cm in that time.
CLEARANCE_STRIDE = 5


@dataclass
class RunResult:
    """A finished run: the log, its tables, and where they were written."""

    log: RunLog
    frame: pd.DataFrame  # log.csv
    subtasks: pd.DataFrame  # subtasks.csv
    evaluation: pd.DataFrame  # evaluation.csv
    out: pathlib.Path | None


def prepare_run_folder(out: pathlib.Path, force: bool) -> pathlib.Path:
    """Creates the run folder; an existing, non-empty one is refused unless `force`."""
    out = pathlib.Path(out)
    if out.exists() and any(out.iterdir()) and not force:
        raise FileExistsError(f"run folder {out} exists and is not empty; use --force to overwrite it")
    out.mkdir(parents=True, exist_ok=True)
    return out


def input_hash(scenario: Scenario) -> str:
    """SHA-256 of the resolved scenario and of every file it names (dance, postures, control points)."""
    digest = hashlib.sha256(json.dumps(dataclasses.asdict(scenario), sort_keys=True, default=str).encode())
    for path in (scenario.dance_path, *(getattr(scenario.controller, name, None)
                                        for name in ("postures_path", "control_points_path"))):
        if path:
            digest.update(pathlib.Path(path).read_bytes())
    return digest.hexdigest()


def evaluate(log: RunLog, task: Task, *, final_targets_W, not_applicable,
             clearance_m=None) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(log.csv frame with clearance, subtasks.csv, evaluation.csv) of a run's log."""
    if clearance_m is None:
        meter = ClearanceMeter()
        clearance_m, adonis = meter.clearances(log.q, stride=CLEARANCE_STRIDE), meter.adonis
    else:
        _, adonis = make_adonis_diagram()
    frame = log.to_frame()
    frame["min_clearance_m"] = clearance_m
    metrics = evaluate_log(frame, {s.id: s.hand for s in task.subtasks})
    table = subtask_table(log, frame, task, adonis, clearance_m, metrics, final_targets_W=final_targets_W,
                          not_applicable=not_applicable)
    return frame, table, evaluation_table(metrics, table, task)


def run_scenario(scenario: Scenario, *, scenario_path: pathlib.Path | str | None = None,
                 out: pathlib.Path | str | None = None, force: bool = False,
                 progress: bool | None = None) -> RunResult:
    """Validates the scenario, simulates the dance and (when `out` is given) writes the run folder.

    Any input problem raises TaskError before a folder is made or a step is simulated. If the
    simulation diverges or is interrupted, the log so far is written before the error propagates.
    """
    task = validate_scenario(scenario, scenario_path)
    meshcat = None
    if scenario.output.playback:
        from adonis_drake.sim.playback import make_local_meshcat

        meshcat = make_local_meshcat()
    handles = make_macarena_diagram(scenario, task, meshcat=meshcat)
    if out is not None:
        out = prepare_run_folder(pathlib.Path(out), force)
    try:
        log = run(handles, progress=progress)
    except (SimulationDivergedError, KeyboardInterruptWithLog) as e:
        if out is not None:
            write_csv_atomic(out / "log.csv", e.log.to_frame())
            e.args = (f"{e.args[0]}; the log so far is in {out / 'log.csv'}",)
        raise
    frame, table, evaluation = evaluate(log, task, final_targets_W=handles.final_targets_W,
                                        not_applicable=handles.not_applicable)
    if out is not None:
        name = scenario.entry.name
        write_csv_atomic(out / "log.csv", frame)
        write_csv_atomic(out / "subtasks.csv", table)
        write_csv_atomic(out / "evaluation.csv", evaluation)
        write_manifest(out / "manifest.json", config=dataclasses.asdict(scenario.controller), extra={
            "controller": name,
            "scenario": dataclasses.asdict(scenario),
            "scenario_path": str(scenario_path) if scenario_path else None,
            "task_path": scenario.dance_path,
            "task": dataclasses.asdict(task),
            "input_sha256": input_hash(scenario),
            "simulated_s": float(log.time_s[-1]),
            "wall_s": log.wall_time_s,
            "real_time_factor": log.real_time_factor,
        })
        if meshcat is not None:
            from adonis_drake.sim.playback import playback_html

            write_text_atomic(out / f"playback_{scenario.entry.stem}.html", playback_html(meshcat, handles.visualizer))
        write_text_atomic(out / "summary.txt", format_summary(name, log, table))
    return RunResult(log=log, frame=frame, subtasks=table, evaluation=evaluation, out=out)


def evaluate_run_folder(folder: pathlib.Path | str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Recomputes subtasks.csv and evaluation.csv of a run folder from its log.csv (and the dance
    named in its manifest); the force field's end points are read from the logged EPs."""
    folder = pathlib.Path(folder)
    if not (folder / "log.csv").is_file():
        raise FileNotFoundError(f"{folder / 'log.csv'} does not exist: not a run folder")
    frame = pd.read_csv(folder / "log.csv")
    manifest_path = folder / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    controller = manifest.get("controller", "joint-torque")
    task = load_task(manifest.get("task_path", DEFAULT_TASK_PATH))
    log = RunLog.from_frame(frame, controller)
    clearance = frame["min_clearance_m"].to_numpy(dtype=float) if "min_clearance_m" in frame.columns else None
    final_targets, not_applicable = None, []
    if {f"{h}_ep_x" for h in ("right", "left")} <= set(frame.columns):  # judged by its own end points
        windows = subtask_windows(frame)
        final_targets = {k: frame[[f"{task.subtask(k).hand}_ep_{a}" for a in "xyz"]].to_numpy()[i1 - 1]
                         for k, (_, i1) in windows.items()}
        not_applicable = [s.id for s in task.subtasks if s.id not in windows]
    _, table, evaluation = evaluate(log, task, final_targets_W=final_targets, not_applicable=not_applicable,
                                    clearance_m=clearance)
    write_csv_atomic(folder / "subtasks.csv", table)
    write_csv_atomic(folder / "evaluation.csv", evaluation)
    return table, evaluation


def run_macarena(controller_name: str, *, task_path: pathlib.Path | str | None = None, config: object | None = None,
                 out: pathlib.Path | str | None = None, force: bool = False,
                 progress: bool | None = None) -> RunResult:
    """`run_scenario` of a scenario built in code: the dance (default tasks/macarena.yaml) by one
    controller with `config` (default settings if None)."""
    from adonis_drake.sim.scenario import scenario_for, with_overrides

    scenario = with_overrides(scenario_for(controller_name, config), dance_path=task_path)
    return run_scenario(scenario, out=out, force=force, progress=progress)
