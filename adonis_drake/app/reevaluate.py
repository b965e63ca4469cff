"""`adonis-drake evaluate DIR`: a run folder's tables recomputed from the folder alone.

Only what the folder holds is read: its manifest, its log and the copies of its inputs, whose
hashes are checked against the manifest. The log is validated (columns, numbers, monotone time, row
count) before anything is computed. New tables are written beside the originals
(`subtasks.reevaluated.csv`, `evaluation.reevaluated.csv`), or over them with `force`.
"""

import math
import pathlib
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from adonis_drake.app.files import LOG_NAME, sha256_of, write_csv_atomic
from adonis_drake.app.run_folder import PARTIAL_SUFFIX, FolderLock, RunFolderError, read_manifest
from adonis_drake.app.runs import INPUTS, evaluate
from adonis_drake.controllers.registry import CONTROLLERS
from adonis_drake.errors import interrupted_while
from adonis_drake.evaluation.run_log import RunLog
from adonis_drake.model import HANDS, JOINT_NAMES
from adonis_drake.tasks import Task, load_task

REQUIRED_COLUMNS = ["time_s", "subtask", *(f"q_{n}" for n in JOINT_NAMES), *(f"v_{n}" for n in JOINT_NAMES),
                    *(f"{h}_palm_{a}" for h in HANDS for a in "xyz"), *(f"{h}_palm_v{a}" for h in HANDS for a in "xyz")]


@dataclass
class Reevaluation:
    """What `evaluate_run_folder` computed, where it wrote it, and what it noticed."""

    subtasks: pd.DataFrame
    evaluation: pd.DataFrame
    written: list[pathlib.Path]
    notes: list[str] = field(default_factory=list)
    differs: bool = False  # a recomputed table differs from the stored one (edited, or not this code's)


def differences(stored: pathlib.Path, recomputed: pathlib.Path, limit: int = 3) -> str:
    """The cells in which two tables of one row per subtask differ, as text: up to `limit` of them
    (column, subtask, stored and recomputed text) and how many in all."""
    import csv

    def rows(path):
        with path.open(newline="") as f:
            return list(csv.DictReader(f))

    a, b = rows(stored), rows(recomputed)
    if len(a) != len(b) or (a and a[0].keys() != b[0].keys()):
        return f"{len(a)} rows of columns {list(a[0]) if a else []} stored, {len(b)} rows recomputed"
    cells = [(column, old.get("subtask", i), old[column], new[column])
             for i, (old, new) in enumerate(zip(a, b, strict=True)) for column in old if old[column] != new[column]]
    shown = "; ".join(f"{column} of subtask {k}: {x or '(empty)'} stored, {y or '(empty)'} recomputed"
                      for column, k, x, y in cells[:limit])
    return shown + (f"; and {len(cells) - limit} more cells" if len(cells) > limit else "")


def _shown(value) -> str:
    """A table's cell as a message shows it: a number plainly, an empty cell as such."""
    value = value.item() if isinstance(value, np.generic) else value
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "an empty cell (NaN)"
    return repr(value)


def read_log(path: pathlib.Path, expected_rows: int | None, subtask_ids: set[int] | None = None) -> pd.DataFrame:
    """A run's log.parquet, validated: every required column present and numeric, no NaN, time
    strictly increasing, (when the manifest says) the row count it was written with, and (when
    given) every `subtask` one of `subtask_ids`. Rows are counted from 0, as the file's own rows."""
    import pyarrow

    try:
        frame = pd.read_parquet(path, engine="pyarrow")
    except FileNotFoundError:
        if path.with_name("log.csv").is_file():
            raise RunFolderError(f"{path}: missing; the folder has a log.csv, written before run logs were Parquet: "
                                 f"rerun it (adonis-drake run {path.parent / 'inputs' / 'scenario.yaml'})") from None
        raise RunFolderError(f"{path}: missing; the run folder has no log") from None
    except (OSError, pyarrow.ArrowException, ValueError) as e:
        raise RunFolderError(f"{path}: not a readable Parquet log ({str(e).splitlines()[0]})") from None
    missing = [c for c in REQUIRED_COLUMNS if c not in frame.columns]
    if missing:
        raise RunFolderError(f"{path}: missing columns {missing[:5]}{' ...' if len(missing) > 5 else ''}")
    if len(frame) < 2:
        raise RunFolderError(f"{path}: {len(frame)} data rows; a log needs at least 2")
    for column in frame.columns:
        values = pd.to_numeric(frame[column], errors="coerce")
        bad = np.flatnonzero(~np.isfinite(values.to_numpy(dtype=float)))
        if len(bad):
            raise RunFolderError(f"{path}: column {column}, row {bad[0]}: expected a finite "
                                 f"number, got {_shown(frame[column].iloc[bad[0]])}")
        frame[column] = values
    steps = np.diff(frame["time_s"].to_numpy())
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise RunFolderError(f"{path}: time_s does not increase at row {row}")
    if subtask_ids is not None:
        bad = np.flatnonzero(~frame["subtask"].isin(subtask_ids).to_numpy())
        if len(bad):
            raise RunFolderError(f"{path}: column subtask, row {bad[0]}: expected one of the dance's subtask ids "
                                 f"{sorted(subtask_ids)} (0 before the first), got {frame['subtask'].iloc[bad[0]]!r}")
    if expected_rows is not None and len(frame) != expected_rows:
        raise RunFolderError(f"{path}: {len(frame)} rows, but the manifest says the run logged {expected_rows}; "
                             f"the log was truncated or changed")
    return frame


def _is_points(value, depth: int) -> bool:
    """Whether `value` is {subtask id: 3-vector lists} (depth 1) or {subtask id: {hand: 3-vector}} (depth 2)."""
    if not isinstance(value, dict) or not all(isinstance(k, str) and k.isdigit() for k in value):
        return False
    if depth == 2:
        return all(isinstance(v, dict) and set(v) <= set(HANDS) and all(_is_vector(p) for p in v.values())
                   for v in value.values())
    return all(isinstance(v, list) and all(_is_vector(p) for p in v) for v in value.values())


def _is_whole(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)  # JSON's true is not a count


def _is_vector(value) -> bool:
    return (isinstance(value, list) and len(value) == 3
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value))


# What `evaluate` reads from a manifest: each field, a test of its value and what it should be. A
# folder whose manifest was edited by hand is refused naming the field, not evaluated on a guess.
MANIFEST_FIELDS = {
    "controller": (lambda v: v in CONTROLLERS, f"one of {list(CONTROLLERS)}"),
    "log_rows": (lambda v: _is_whole(v) and v >= 2, "the whole number of rows logged"),
    "controls_palm_orientation": (lambda v: isinstance(v, bool), "true or false"),
    "not_applicable": (lambda v: isinstance(v, list) and all(map(_is_whole, v)), "a list of subtask ids"),
    "final_targets_W": (lambda v: v is None or _is_points(v, 2), "null or {subtask id: {hand: [x, y, z]}}"),
    "via_points_W": (lambda v: _is_points(v, 1), "{subtask id: [[x, y, z], ...]}"),
}


def _check_manifest(folder: pathlib.Path, manifest: dict) -> None:
    """RunFolderError naming the first field of MANIFEST_FIELDS that is missing or malformed."""
    for name, (valid, expected) in MANIFEST_FIELDS.items():
        if name not in manifest:
            raise RunFolderError(f"{folder / 'manifest.json'}: {name}: missing (a folder edited by hand, or written "
                                 f"by an older adonis_drake before runs stored how they are judged: rerun it)")
        if not valid(manifest[name]):
            raise RunFolderError(f"{folder / 'manifest.json'}: {name}: expected {expected}, got {manifest[name]!r:.80}")


def _check_controller(folder: pathlib.Path, controller: str) -> None:
    """RunFolderError unless the stored scenario (checked against its hash) names the manifest's controller."""
    from adonis_drake.sim.scenario import load_scenario

    stored = load_scenario(folder / INPUTS / "scenario.yaml").entry.name
    if stored != controller:
        raise RunFolderError(f"{folder / 'manifest.json'}: controller: {controller!r}, but the run's stored scenario "
                             f"({folder / INPUTS / 'scenario.yaml'}) is for {stored!r}; the folder cannot be trusted")


def _checked_inputs(folder: pathlib.Path, manifest: dict) -> list[str]:
    """Checks every stored input against its hash (RunFolderError if one changed); returns notes on
    originals that changed since the run (the stored copies are what is used)."""
    inputs = manifest.get("inputs")
    if not isinstance(inputs, dict) or f"{INPUTS}/dance.yaml" not in inputs:
        raise RunFolderError(f"{folder / 'manifest.json'}: inputs: expected the stored inputs and their hashes "
                             f"(a folder written before run folders kept their inputs cannot be re-evaluated)")
    notes = []
    for name, entry in inputs.items():
        if not isinstance(entry, dict) or not isinstance(entry.get("sha256"), str):
            raise RunFolderError(f"{folder / 'manifest.json'}: inputs.{name}: expected {{sha256, source}}, "
                                 f"got {entry!r}")
        if not name.startswith(f"{INPUTS}/") or ".." in pathlib.PurePosixPath(name).parts:
            raise RunFolderError(f"{folder / 'manifest.json'}: inputs: {name!r} is not a file under {INPUTS}/")
        stored = folder / name
        if not stored.is_file() or sha256_of(stored) != entry.get("sha256"):
            raise RunFolderError(f"{stored}: {'missing' if not stored.is_file() else 'changed after the run'} "
                                 f"(its SHA-256 does not match the manifest's); the folder cannot be trusted")
        source, then = entry.get("source"), entry.get("source_sha256", entry["sha256"])  # the original when it ran
        if source and pathlib.Path(source).is_file() and sha256_of(pathlib.Path(source)) != then:
            notes.append(f"{source} has changed since this run; the copy the run used ({stored}) is evaluated")
    return notes


def evaluate_run_folder(folder: pathlib.Path | str, *, partial: bool = False, force: bool = False) -> Reevaluation:
    """Recomputes subtasks.csv and evaluation.csv of a run folder from its log.parquet and its stored
    dance; the force field's end points are read from the logged EPs."""
    folder = pathlib.Path(folder)
    if not folder.is_dir():
        raise RunFolderError(f"{folder}: no such run folder")
    lock = FolderLock(folder.with_name(folder.name.removesuffix(PARTIAL_SUFFIX)), busy_advice="wait for it to finish")
    lock.acquire()
    try:
        return _evaluate_locked(folder, partial=partial, force=force)
    except KeyboardInterrupt as e:  # say what it was doing; what it writes is written whole or not at all
        raise interrupted_while(e, f"while evaluating {folder} (each table is written whole or not at all)") from None
    finally:
        lock.release()


def _evaluate_locked(folder: pathlib.Path, *, partial: bool, force: bool) -> Reevaluation:
    manifest = read_manifest(folder)
    status = manifest.get("status")
    if status is None:
        raise RunFolderError(f"{folder / 'manifest.json'}: no status: the folder was written by an older adonis_drake "
                             f"(before run folders kept a status and their inputs); rerun it")
    if status != "complete" and not partial:
        raise RunFolderError(f"{folder}: the run did not complete (status {status}: {manifest.get('message', '')}); "
                             f"`evaluate --partial` computes tables from what it logged")
    _check_manifest(folder, manifest)
    controller = manifest["controller"]
    notes = _checked_inputs(folder, manifest)
    _check_controller(folder, controller)
    task = load_task(folder / INPUTS / "dance.yaml")
    frame = read_log(folder / LOG_NAME, manifest["log_rows"], {0, *(s.id for s in task.subtasks)})
    log = RunLog.from_frame(frame, controller)
    clearance = frame["min_clearance_m"].to_numpy(dtype=float) if "min_clearance_m" in frame.columns else None
    targets = manifest["final_targets_W"]
    final_targets = None if targets is None else {
        int(k): {hand: np.asarray(p, dtype=float) for hand, p in by_hand.items()} for k, by_hand in targets.items()}
    vias = {int(k): np.reshape(np.asarray(v, dtype=float), (-1, 3)) for k, v in manifest["via_points_W"].items()}
    _, table, evaluation = evaluate(log, task, final_targets_W=final_targets, not_applicable=manifest["not_applicable"],
                                    controls_palm_orientation=manifest["controls_palm_orientation"],
                                    clearance_m=clearance, via_points_W=vias or None,
                                    cut=manifest["status"] != "complete")
    written, differs = [], False
    for name, new in (("subtasks", table), ("evaluation", evaluation)):
        original = folder / f"{name}.csv"
        target = original if force else folder / f"{name}.reevaluated.csv"
        before = original.read_bytes() if original.is_file() else None
        try:
            write_csv_atomic(target, new)
        except OSError as e:  # e.g. a full disk: the folder is as it was (atomic writes)
            raise RunFolderError(f"{target}: cannot be written ({e.strerror or e}); the run folder is unchanged"
                                 + (f", but {written[0].name} was written" if written else "")) from None
        written.append(target)
        if before is not None and target != original:
            if before == target.read_bytes():
                notes.append(f"{target.name} is identical to the stored {original.name}")
            else:
                differs = True
                notes.append(f"{target.name} is DIFFERENT from the stored {original.name}: "
                             f"{differences(original, target)}")
    return Reevaluation(subtasks=table, evaluation=evaluation, written=written, notes=notes, differs=differs)


def _stored_run(folder: pathlib.Path) -> tuple[dict, pd.DataFrame, Task]:
    """(manifest, validated log, stored dance) of a run folder, complete or partial, from the folder alone."""
    if not folder.is_dir():
        raise RunFolderError(f"{folder}: no such run folder")
    manifest = read_manifest(folder)
    if not (folder / INPUTS / "dance.yaml").is_file():
        raise RunFolderError(f"{folder / INPUTS / 'dance.yaml'}: missing; the run folder has no stored dance")
    rows = manifest.get("log_rows")
    frame = read_log(folder / LOG_NAME, rows if isinstance(rows, int) else None)
    return manifest, frame, load_task(folder / INPUTS / "dance.yaml")


def write_run_filmstrip(folder: pathlib.Path | str, out: pathlib.Path | str | None = None) -> pathlib.Path:
    """The filmstrip of any run folder (`reporting.filmstrip`), written to `out` (default DIR/filmstrip.png)."""
    from adonis_drake.reporting.filmstrip import write_filmstrip

    folder = pathlib.Path(folder)
    manifest, frame, task = _stored_run(folder)
    title = (f"{manifest.get('controller', 'run')} dancing {pathlib.Path(str(manifest.get('task_path', ''))).name}: "
             f"the middle and the end of every step it performed")
    return write_filmstrip(frame, task, pathlib.Path(out) if out else folder / "filmstrip.png", title)


def write_runs_video(folders: list[pathlib.Path | str], out: pathlib.Path | str, *, fps: float | None = None) -> int:
    """The side-by-side video of run folders (`reporting.video`); returns the number of frames."""
    from adonis_drake.reporting.video import FPS, write_video

    runs = []
    for folder in map(pathlib.Path, folders):
        manifest, frame, task = _stored_run(folder)
        runs.append((str(manifest.get("controller", folder.name)), frame, task))
    return write_video(runs, pathlib.Path(out), fps=fps or FPS)
