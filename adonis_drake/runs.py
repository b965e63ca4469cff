"""One Macarena run end to end: dance file -> diagram -> simulation -> run folder.

The run folder holds `log.csv` (one row per 1 ms step), `subtasks.csv` (one row per subtask) and
`manifest.json` (versions, config, command line), and optionally a Meshcat playback.
"""

import dataclasses
import hashlib
import json
import pathlib
from dataclasses import dataclass

import numpy as np
import pandas as pd

from adonis_drake.diagrams import CONTROLLERS, make_macarena_diagram
from adonis_drake.evaluate import EVALUATION_COLUMNS, bell_correlation, evaluate_log, subtask_windows
from adonis_drake.goals import ClearanceMeter, check_goal
from adonis_drake.io import write_csv_atomic, write_manifest, write_text_atomic
from adonis_drake.simulate import KeyboardInterruptWithLog, RunLog, SimulationDivergedError, run
from adonis_drake.tasks import (
    DEFAULT_TASK_PATH,
    Task,
    check_gains,
    check_reachability,
    load_task,
    model_limits_deg,
)

# Clearance is evaluated every this many log rows (5 ms): the arms move < 1 cm in that time.
CLEARANCE_STRIDE = 5


@dataclass
class RunResult:
    """A finished run: the log, the per-subtask table, and where they were written."""

    log: RunLog
    frame: pd.DataFrame
    subtasks: pd.DataFrame
    out: pathlib.Path | None
    metrics: pd.DataFrame  # evaluate_log's kinematic measures, one row per subtask in the log


def prepare_run_folder(out: pathlib.Path, force: bool) -> pathlib.Path:
    """Creates the run folder; an existing, non-empty one is refused unless `force`."""
    out = pathlib.Path(out)
    if out.exists() and any(out.iterdir()) and not force:
        raise FileExistsError(f"run folder {out} exists and is not empty; use --force to overwrite it")
    out.mkdir(parents=True, exist_ok=True)
    return out


def default_config(controller: str):
    """The default config dataclass of a controller."""
    if controller == "joint-torque":
        from adonis_drake.joint_torque import JointTorqueConfig

        return JointTorqueConfig()
    if controller == "force-field":
        from adonis_drake.force_field import ForceFieldConfig

        return ForceFieldConfig()
    raise ValueError(f"unknown controller {controller!r}; expected one of {list(CONTROLLERS)}")


# Force-field acceptance (issue 4): the palm ends within 3 cm of the subtask's final EP.
FORCE_FIELD_TOLERANCE_M = 0.03


def subtask_table(log: RunLog, frame: pd.DataFrame, task: Task, handles, clearance_m: np.ndarray,
                  metrics: pd.DataFrame) -> pd.DataFrame:
    """subtasks.csv: one row per subtask of the dance, in order.

    Columns: subtask, hand, start_s, end_s, duration_s, jerk_m2_s5, reached, goal_error (m for
    Cartesian goals or end-point targets, degrees for joint goals), applicable (False for subtasks
    the controller cannot do: no time, no jerk), palm_normal_error_deg, min_clearance_m (hand and
    forearm to head and torso over the subtask), bell_correlation (the correlation of the subtask's
    rest-to-rest speed profile with the minimum-jerk bell: near 1 for a single reach, lower where
    intermediate points make it several humps).
    """
    measured = metrics.set_index("subtask")
    windows = subtask_windows(frame)
    rows = []
    for s in task.subtasks:
        row = {"subtask": s.id, "hand": s.hand, "start_s": np.nan, "end_s": np.nan, "duration_s": np.nan,
               "jerk_m2_s5": np.nan, "reached": False, "goal_error": np.nan,
               "applicable": s.id not in handles.not_applicable, "palm_normal_error_deg": np.nan,
               "min_clearance_m": np.nan, "bell_correlation": np.nan}
        if s.id in windows:
            i0, i1 = windows[s.id]
            row.update({k: measured.loc[s.id, k] for k in ("start_s", "end_s", "duration_s", "jerk_m2_s5")})
            if handles.final_targets_W is not None:
                error = float(np.linalg.norm(log.p_W_palm[s.hand][i1] - handles.final_targets_W[s.id]))
                row.update(reached=error <= FORCE_FIELD_TOLERANCE_M, goal_error=error)
            else:
                result = check_goal(handles.adonis, s, log.q[i1])
                row.update(reached=result.reached, goal_error=result.goal_error,
                           palm_normal_error_deg=result.palm_normal_error_deg)
            row["min_clearance_m"] = float(np.min(clearance_m[i0:i1 + 1]))
            row["bell_correlation"] = bell_correlation(log.time_s[i0:i1 + 1], log.v_W_palm[s.hand][i0:i1 + 1])
        rows.append(row)
    return pd.DataFrame(rows)


def _input_hash(task_path: pathlib.Path, config) -> str:
    digest = hashlib.sha256(pathlib.Path(task_path).read_bytes())
    digest.update(json.dumps(dataclasses.asdict(config), sort_keys=True, default=str).encode())
    for extra in ("postures_path", "control_points_path"):
        path = getattr(config, extra, None)
        if path:
            digest.update(pathlib.Path(path).read_bytes())
    return digest.hexdigest()


def run_macarena(controller: str, *, task_path: pathlib.Path | str = DEFAULT_TASK_PATH, config=None,
                 out: pathlib.Path | None = None, force: bool = False, playback: bool = False,
                 progress: bool | None = None) -> RunResult:
    """Validates the inputs, simulates the dance and (when `out` is given) writes the run folder.

    Any input problem raises TaskError before the simulation starts. If the simulation diverges
    or is interrupted, the log so far is written before the error propagates.
    """
    config = config if config is not None else default_config(controller)
    # Everything is validated against the model before a folder is made or a step is simulated:
    # the dance (names, sizes, limits, reach), the gains, then (in the builder) the controller's data.
    from adonis_drake.model import make_adonis_diagram

    _, model = make_adonis_diagram()
    task = load_task(task_path, limits_deg=model_limits_deg(model))
    check_reachability(task, model, task_path)
    gains = config.gains if controller == "joint-torque" else config.servo_gains
    check_gains(gains, model, "<config>", "gains" if controller == "joint-torque" else "servo_gains")
    meshcat = None
    if playback:
        from adonis_drake.playback import make_local_meshcat

        meshcat = make_local_meshcat()
    handles = make_macarena_diagram(controller, task, config, meshcat=meshcat)
    if out is not None:
        out = prepare_run_folder(out, force)
    try:
        log = run(handles, progress=progress)
    except (SimulationDivergedError, KeyboardInterruptWithLog) as e:
        if out is not None:
            write_csv_atomic(out / "log.csv", e.log.to_frame())
            e.args = (f"{e.args[0]}; the log so far is in {out / 'log.csv'}",)
        raise
    meter = ClearanceMeter()
    clearance = meter.clearances(log.q, stride=CLEARANCE_STRIDE)
    frame = log.to_frame()
    frame["min_clearance_m"] = clearance
    metrics = evaluate_log(frame, {s.id: s.hand for s in task.subtasks})
    table = subtask_table(log, frame, task, handles, clearance, metrics)
    if out is not None:
        write_csv_atomic(out / "log.csv", frame)
        write_csv_atomic(out / "subtasks.csv", table)
        write_manifest(out / "manifest.json", config=dataclasses.asdict(config), extra={
            "controller": controller,
            "task_path": str(task_path),
            "task": dataclasses.asdict(task),
            "input_sha256": _input_hash(pathlib.Path(task_path), config),
            "simulated_s": float(log.time_s[-1]),
            "wall_s": log.wall_time_s,
            "real_time_factor": log.real_time_factor,
        })
        if playback:
            from adonis_drake.playback import write_playback_html

            write_playback_html(meshcat, handles.visualizer, out / f"playback_{controller.replace('-', '_')}.html")
        write_text_atomic(out / "summary.txt", format_summary(controller, log, table))
    return RunResult(log=log, frame=frame, subtasks=table, out=out, metrics=metrics)


def format_summary(controller: str, log: RunLog, table: pd.DataFrame) -> str:
    """A few lines: speed, reached count, clearance, and the per-subtask table."""
    applicable = table[table["applicable"]]
    reached = int(applicable["reached"].sum())
    lines = [
        f"{controller}: {log.time_s[-1]:.2f} s simulated in {log.wall_time_s:.2f} s wall "
        f"(real-time factor {log.real_time_factor:.1f})",
        f"subtasks reached: {reached}/{len(applicable)} applicable ({len(table) - len(applicable)} not applicable); "
        f"minimum hand/forearm clearance to head/torso {applicable['min_clearance_m'].min() * 100:.2f} cm",
        table.to_string(index=False, float_format=lambda x: f"{x:.4g}"),
    ]
    return "\n".join(lines) + "\n"


def evaluation_table(result: RunResult, task) -> pd.DataFrame:
    """The evaluator's table for one run (its measures with the run's reached and goal error), with a
    row (NaN) for every subtask the controller did not do."""
    full = pd.DataFrame({"subtask": [s.id for s in task.subtasks], "hand": [s.hand for s in task.subtasks]})
    merged = full.merge(result.metrics.drop(columns=["hand", "reached", "goal_error"]), on="subtask", how="left")
    merged["reached"] = result.subtasks["reached"].to_numpy()
    merged["goal_error"] = result.subtasks["goal_error"].to_numpy()
    merged["applicable"] = result.subtasks["applicable"].to_numpy()
    return merged[["subtask", "hand", *[c for c in EVALUATION_COLUMNS if c not in ("subtask", "hand")], "applicable"]]


def log_from_frame(frame: pd.DataFrame, controller: str = "") -> RunLog:
    """A RunLog rebuilt from a saved log.csv table."""
    from adonis_drake.model import HANDS, JOINT_NAMES

    def columns(names):
        return frame[names].to_numpy(dtype=float)

    return RunLog(time_s=frame["time_s"].to_numpy(dtype=float), q=columns([f"q_{n}" for n in JOINT_NAMES]),
                  v=columns([f"v_{n}" for n in JOINT_NAMES]), subtask=frame["subtask"].to_numpy().astype(int),
                  p_W_palm={h: columns([f"{h}_palm_{a}" for a in "xyz"]) for h in HANDS},
                  v_W_palm={h: columns([f"{h}_palm_v{a}" for a in "xyz"]) for h in HANDS}, controller=controller)


def evaluate_run_folder(folder: pathlib.Path | str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Recomputes subtasks.csv and evaluation.csv of a run folder from its log.csv (and the dance
    named in its manifest); the force field's end points are read from the logged EPs."""
    from types import SimpleNamespace

    from adonis_drake.model import make_adonis_diagram

    folder = pathlib.Path(folder)
    if not (folder / "log.csv").is_file():
        raise FileNotFoundError(f"{folder / 'log.csv'} does not exist: not a run folder")
    frame = pd.read_csv(folder / "log.csv")
    manifest_path = folder / "manifest.json"
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    controller = manifest.get("controller", "joint-torque")
    task = load_task(manifest.get("task_path", DEFAULT_TASK_PATH))
    log = log_from_frame(frame, controller)
    if "min_clearance_m" in frame.columns:
        clearance = frame["min_clearance_m"].to_numpy(dtype=float)
    else:
        clearance = ClearanceMeter().clearances(log.q, stride=CLEARANCE_STRIDE)
    _, adonis = make_adonis_diagram()
    windows = subtask_windows(frame)
    final_targets, not_applicable = None, []
    if controller == "force-field":
        final_targets = {k: frame[[f"{task.subtask(k).hand}_ep_{a}" for a in "xyz"]].to_numpy()[i1 - 1]
                         for k, (_, i1) in windows.items()}
        not_applicable = [s.id for s in task.subtasks if s.id not in windows]
    handles = SimpleNamespace(adonis=adonis, final_targets_W=final_targets, not_applicable=not_applicable)
    metrics = evaluate_log(frame, {s.id: s.hand for s in task.subtasks})
    table = subtask_table(log, frame, task, handles, clearance, metrics)
    evaluation = evaluation_table(RunResult(log=log, frame=frame, subtasks=table, out=folder, metrics=metrics), task)
    write_csv_atomic(folder / "subtasks.csv", table)
    write_csv_atomic(folder / "evaluation.csv", evaluation)
    return table, evaluation
