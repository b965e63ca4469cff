"""One run end to end: scenario -> diagram -> simulation -> evaluation -> run folder.

A run folder holds `log.parquet` (one row per plant step), `subtasks.csv` and `evaluation.csv` (one row
per subtask), `manifest.json` (status, versions, the resolved scenario, command line, the inputs'
hashes), `summary.txt`, `inputs/` (copies of the scenario, the dance and the controller's plan files:
the folder alone is enough to evaluate or rerun it), and optionally a Meshcat playback. It is written
as a transaction (see `run_folder`): complete, or left as `TARGET.partial/` with its status.
"""

import contextlib
import dataclasses
import hashlib
import json
import pathlib
from dataclasses import dataclass

import numpy as np
import pandas as pd
from pydrake.common.yaml import yaml_dump_typed

from adonis_drake.app.files import (
    LOG_NAME,
    provenance,
    sha256_of,
    write_csv_atomic,
    write_log_atomic,
    write_text_atomic,
)
from adonis_drake.app.reuse import code_hash, output_hashes
from adonis_drake.app.run_folder import StagedRunFolder, read_manifest, update_manifest
from adonis_drake.controllers.plan import shared_postures
from adonis_drake.controllers.registry import plan_files
from adonis_drake.errors import interrupt_message
from adonis_drake.evaluation.body import body_problems
from adonis_drake.evaluation.contact import asked_touches
from adonis_drake.evaluation.goals import ClearanceMeter, exempt_at
from adonis_drake.evaluation.metrics import evaluate_log
from adonis_drake.evaluation.run_log import RunLog
from adonis_drake.evaluation.tables import evaluation_table, subtask_table
from adonis_drake.reporting.summary import format_summary
from adonis_drake.sim.diagrams import make_macarena_diagram
from adonis_drake.sim.scenario import Scenario, check_limits, dump_scenario, validate_scenario
from adonis_drake.sim.simulate import KeyboardInterruptWithLog, SimulationDivergedError, run
from adonis_drake.tasks import Task

# Clearance is evaluated every this many log rows (5 ms): the arms move < 1 cm in that time.
CLEARANCE_STRIDE = 5

INPUTS = "inputs"


@dataclass
class RunResult:
    """A finished run: the log, its tables, and where they were written."""

    log: RunLog
    frame: pd.DataFrame  # log.parquet
    subtasks: pd.DataFrame  # subtasks.csv
    evaluation: pd.DataFrame  # evaluation.csv
    out: pathlib.Path | None


def input_hash(scenario: Scenario) -> str:
    """SHA-256 of the resolved scenario and of every file it names (dance, postures, control points)."""
    digest = hashlib.sha256(json.dumps(dataclasses.asdict(scenario), sort_keys=True, default=str).encode())
    for path in (scenario.dance_path, *plan_files(scenario.controller).values()):
        digest.update(pathlib.Path(path).read_bytes())
    return digest.hexdigest()


def store_inputs(folder: pathlib.Path, scenario: Scenario, scenario_path, task: Task) -> tuple[Scenario, dict]:
    """Copies the dance and every file the controller's config names into `folder/inputs/`, writes
    the IK plan there as `postures.yaml` when the controller planned from the dance, and the scenario
    rewritten to name the copies (so it reruns without re-planning); returns that scenario and the
    manifest's `inputs` entry ({file: {sha256, source, source_sha256}}: the copy's hash, and the
    original's then, which differs for the rewritten scenario)."""
    inputs = folder / INPUTS
    inputs.mkdir()
    entries = {}

    def copy(source, name: str) -> str:
        data = pathlib.Path(source).read_bytes()
        (inputs / name).write_bytes(data)
        digest = hashlib.sha256(data).hexdigest()
        entries[f"{INPUTS}/{name}"] = {"sha256": digest, "source": str(source), "source_sha256": digest}
        return name

    config = scenario.controller
    plans = {name: copy(path, f"{name.removesuffix('_path')}.yaml") for name, path in plan_files(config).items()}
    if scenario.entry.reads_ik_plan(config):
        write_text_atomic(inputs / "postures.yaml", "# Key postures planned by InverseKinematics from the dance.\n"
                          + yaml_dump_typed(shared_postures(task)))
        entries[f"{INPUTS}/postures.yaml"] = {"sha256": sha256_of(inputs / "postures.yaml"),
                                              "source": "planned from the dance (adonis_drake.planning.ik_postures)"}
        plans["postures_path"] = "postures.yaml"
    stored = dataclasses.replace(scenario, dance_path=copy(scenario.dance_path, "dance.yaml"),
                                 controller=dataclasses.replace(config, **plans),
                                 output=dataclasses.replace(scenario.output, folder=""))
    write_text_atomic(inputs / "scenario.yaml", "# The scenario of this run; its paths name the copies beside it.\n"
                      + dump_scenario(stored))
    entries[f"{INPUTS}/scenario.yaml"] = {"sha256": sha256_of(inputs / "scenario.yaml"),
                                          "source": str(scenario_path) if scenario_path else None,
                                          "source_sha256": sha256_of(scenario_path) if scenario_path else None}
    return stored, entries


def evaluate(log: RunLog, task: Task, *, final_targets_W, not_applicable, controls_palm_orientation: bool,
             clearance_m=None, via_points_W=None, cut: bool = False) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """(log frame with clearance, subtasks.csv, evaluation.csv) of a run's log; `cut`: the log ends
    before the run did (`tables.subtask_table`)."""
    meter = ClearanceMeter()
    frame = log.to_frame()
    # A touch the dance asks for leaves its pair out of the clearance over its step and hold.
    touches = asked_touches(task, frame)
    exempt_rows = [(*t.rows, t.bodies) for t in touches]
    if clearance_m is None:
        clearance_m = meter.clearances(log.q, stride=CLEARANCE_STRIDE, exempt_rows=exempt_rows)
    frame["min_clearance_m"] = clearance_m
    metrics = evaluate_log(frame, {s.id: s.hand for s in task.subtasks}, via_points_W=via_points_W)
    table = subtask_table(log, frame, task, meter.adonis, clearance_m, metrics, final_targets_W=final_targets_W,
                          not_applicable=not_applicable,
                          closest_pair=lambda i: meter.clearance(log.q[i], exempt_at(exempt_rows, i))[1],
                          controls_palm_orientation=controls_palm_orientation, cut=cut, touches=touches)
    return frame, table, evaluation_table(metrics, table, task)


def run_scenario(scenario: Scenario, *, scenario_path: pathlib.Path | str | None = None,
                 out: pathlib.Path | str | None = None, force: bool = False,
                 progress: bool | None = None) -> RunResult:
    """Validates the scenario, simulates the dance and (when `out` is given) writes the run folder.

    Any input problem raises TaskError before a folder is made or a step is simulated. A run that
    ends early leaves `out.partial/` with what it computed and its status; `out` is untouched.
    """
    task = validate_scenario(scenario, scenario_path)
    if out is None:
        return _simulate(scenario, task, scenario_path, None, progress)
    with StagedRunFolder(out, force=force) as staging:
        result = run_into_folder(scenario, task, staging.path, scenario_path=scenario_path, progress=progress)
    return dataclasses.replace(result, out=staging.target)


def run_into_folder(scenario: Scenario, task: Task, folder: pathlib.Path, *,
                    scenario_path: pathlib.Path | str | None = None, progress: bool | None = None) -> RunResult:
    """Simulates a validated scenario and writes its run files into the existing `folder`."""
    _, inputs = store_inputs(folder, scenario, scenario_path, task)
    update_manifest(folder, **provenance(), controller=scenario.entry.name, config=dataclasses.asdict(
        scenario.controller), scenario=dataclasses.asdict(scenario), scenario_path=str(scenario_path or ""),
        task_path=scenario.dance_path, task=dataclasses.asdict(task), input_sha256=input_hash(scenario),
        code_sha256=code_hash(), inputs=inputs)
    return _simulate(scenario, task, scenario_path, folder, progress)


def _simulate(scenario: Scenario, task: Task, scenario_path, folder: pathlib.Path | None,
              progress: bool | None) -> RunResult:
    handles = make_macarena_diagram(scenario, task)
    check_limits(scenario, handles.duration_s, scenario_path)  # the longest this controller may take
    if folder is not None:  # how the goals are judged, for `evaluate` of this folder (even a partial one)
        update_manifest(folder, **judging_fields(handles))
    try:
        log = run(handles, progress=progress)
    except (SimulationDivergedError, KeyboardInterruptWithLog) as e:
        if folder is not None:
            write_log_atomic(folder / LOG_NAME, e.log.to_frame())  # first: what was simulated is kept
            _write_partial_tables(folder, task, e.log, handles)
        raise
    try:
        frame, table, evaluation = evaluate(log, task, **judged_by(handles))
        if folder is not None:
            _write_tables(folder, scenario, log, frame, table, evaluation)
    except BaseException as e:  # e.g. Ctrl-C while the tables are written: the finished simulation is kept
        if isinstance(e, KeyboardInterrupt):  # say when: after the simulation, at its tables
            e.args = (f"{interrupt_message(e)} after the simulation had ended (t = {log.time_s[-1]:.3f} s), "
                      f"while its tables were written",)
        if folder is not None:
            e.manifest_fields = {"simulation": "complete", "ended_at_s": float(log.time_s[-1])}
            try:
                if not (folder / LOG_NAME).is_file():
                    write_log_atomic(folder / LOG_NAME, log.to_frame())
                e.manifest_fields["log_rows"] = len(log.time_s)
            except OSError as again:  # e.g. the full disk that stopped the tables: the manifest says so
                e.manifest_fields["log"] = f"not written ({again.strerror or again})"
        raise
    return RunResult(log=log, frame=frame, subtasks=table, evaluation=evaluation, out=folder)


def _write_partial_tables(folder: pathlib.Path, task: Task, log, handles) -> None:
    """The tables of the part of a run that ran (the step it ended in `cut`, the rest `not started`),
    so a partial folder says what was reached, as `evaluate --partial` recomputes it. A failure here
    is recorded in the manifest and leaves the saved log and the run's own error as they are."""
    try:
        _, table, evaluation = evaluate(log, task, **judged_by(handles), cut=True)
        write_csv_atomic(folder / "subtasks.csv", table)
        write_csv_atomic(folder / "evaluation.csv", evaluation)
    except Exception as e:  # e.g. a log too short to measure, or a full disk
        with contextlib.suppress(OSError):  # a disk too full for the note too: the run's error says enough
            update_manifest(folder, tables=f"not written ({type(e).__name__}: {e})"[:300])


def judged_by(handles) -> dict:
    """What `evaluate` needs besides the log and the dance to judge the run as its controller asks:
    the controller's own goal points, the subtasks it cannot do, whether it turns the palms, and the
    plan's via points (keyword arguments of `evaluate`)."""
    return {"final_targets_W": handles.final_targets_W, "not_applicable": list(handles.not_applicable),
            "controls_palm_orientation": handles.controls_palm_orientation, "via_points_W": handles.via_points_W}


def judging_fields(handles) -> dict:
    """`judged_by` for the manifest, every number as its shortest exact repr (JSON), so a
    re-evaluation from the folder gives the same bits."""
    judged = judged_by(handles)
    targets = judged["final_targets_W"]
    return {"controls_palm_orientation": judged["controls_palm_orientation"],
            "final_targets_W": None if targets is None else {
                str(k): {hand: np.asarray(p, dtype=float).tolist() for hand, p in by_hand.items()}
                for k, by_hand in targets.items()},
            "not_applicable": sorted(int(k) for k in judged["not_applicable"]),
            "via_points_W": {str(k): np.asarray(v, dtype=float).tolist() for k, v in judged["via_points_W"].items()}}


def _write_tables(folder, scenario, log, frame, table, evaluation) -> None:
    name = scenario.entry.name
    write_log_atomic(folder / LOG_NAME, frame)
    write_csv_atomic(folder / "subtasks.csv", table)
    write_csv_atomic(folder / "evaluation.csv", evaluation)
    if scenario.output.playback:
        from adonis_drake.sim.playback import playback_html

        write_text_atomic(folder / f"playback_{scenario.entry.stem}.html", playback_html({scenario.entry.stem: frame}))
    write_text_atomic(folder / "summary.txt", format_summary(name, log, table))
    update_manifest(folder, simulation="complete", log_rows=len(log.time_s), simulated_s=float(log.time_s[-1]),
                    wall_s=log.wall_time_s, real_time_factor=log.real_time_factor, body_problems=body_problems(table),
                    outputs_sha256=output_hashes(folder))


def read_run_folder(folder: pathlib.Path) -> RunResult:
    """The RunResult of a complete run folder, from its log and tables as written (`_write_tables`):
    every float there reads back to the same bits."""
    manifest = read_manifest(folder)
    frame = pd.read_parquet(folder / LOG_NAME)
    log = RunLog.from_frame(frame, controller=manifest.get("controller", ""))
    log.wall_time_s = float(manifest.get("wall_s", 0.0))
    return RunResult(log=log, frame=frame, subtasks=pd.read_csv(folder / "subtasks.csv"),
                     evaluation=pd.read_csv(folder / "evaluation.csv"), out=folder)


def run_macarena(controller_name: str, *, task_path: pathlib.Path | str | None = None, config: object | None = None,
                 out: pathlib.Path | str | None = None, force: bool = False,
                 progress: bool | None = None) -> RunResult:
    """`run_scenario` of a scenario built in code: the dance (default tasks/macarena.yaml) by one
    controller with `config` (default settings if None)."""
    from adonis_drake.sim.scenario import scenario_for, with_overrides

    scenario = with_overrides(scenario_for(controller_name, config), dance_path=task_path)
    return run_scenario(scenario, out=out, force=force, progress=progress)
