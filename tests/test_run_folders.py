"""Run folders that cannot lie: complete or not there, one writer, self-contained, every user-caused
failure a clear message with exit 2 (issue 13, one test per item of its list)."""

import contextlib
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
import yaml

from adonis_drake.app import runs
from adonis_drake.app.cli import main
from adonis_drake.app.reevaluate import evaluate_run_folder
from adonis_drake.app.reuse import code_hash, why_not_kept
from adonis_drake.app.run_folder import FolderLock, RunFolderError, StagedRunFolder, partial_path
from adonis_drake.app.runs import run_macarena
from adonis_drake.controllers.joint_torque import JointTorqueConfig
from adonis_drake.controllers.servos import PdGains
from adonis_drake.sim.simulate import KeyboardInterruptWithLog, SimulationDivergedError
from adonis_drake.tasks import DEFAULT_TASK_PATH, TaskError

REPO = DEFAULT_TASK_PATH.parents[1]


def _dance(tmp_path, ids=(1, 2), duration_s=None, name="dance.yaml") -> pathlib.Path:
    """The Macarena cut to `ids` (optionally with every subtask lasting `duration_s`)."""
    dance = yaml.safe_load(DEFAULT_TASK_PATH.read_text())
    dance["subtasks"] = [s for s in dance["subtasks"] if s["id"] in ids]
    if duration_s is not None:
        for s in dance["subtasks"]:
            s["duration_s"] = duration_s
    path = tmp_path / name
    path.write_text(yaml.safe_dump(dance, sort_keys=False))
    return path


def _snapshot(folder: pathlib.Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _manifest(folder: pathlib.Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


@pytest.fixture
def good(tmp_path):
    """A complete joint-torque run folder of a two-subtask dance, and its bytes."""
    folder = tmp_path / "good"
    run_macarena("joint-torque", task_path=_dance(tmp_path), out=folder, progress=False)
    return folder, _snapshot(folder)


def _cli(*args, preexec_fn=None, **kwargs) -> subprocess.Popen:
    """The command line in a child process whose Ctrl-C is the default one, as a terminal gives it (a
    test run started in the background of a non-interactive shell ignores SIGINT, and a child
    inherits that); `preexec_fn` runs in the child after that."""
    def child_setup():
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if preexec_fn is not None:
            preexec_fn()
    return subprocess.Popen([sys.executable, "-m", "adonis_drake.app.cli", *map(str, args)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=child_setup,
                            **kwargs)


def _wait_for(path: pathlib.Path, timeout_s: float = 60.0) -> None:
    end = time.monotonic() + timeout_s
    while not path.exists():
        assert time.monotonic() < end, f"{path} never appeared"
        time.sleep(0.02)


def _wait_for_simulation(partial: pathlib.Path, timeout_s: float = 60.0) -> None:
    """Until the run has built its diagram and is about to simulate: its manifest then records how
    the goals are judged (a fixed sleep after the inputs were written raced a loaded machine)."""
    end = time.monotonic() + timeout_s
    while "controls_palm_orientation" not in (_manifest(partial) if (partial / "manifest.json").exists() else {}):
        assert time.monotonic() < end, f"{partial} never started simulating"
        time.sleep(0.02)


# 1. --force over a good folder, with a run that fails: the good folder survives, the partial says why.

def test_a_diverging_force_run_leaves_the_good_folder_and_a_diverged_partial(tmp_path, good, monkeypatch):
    folder, before = good
    monkeypatch.setattr("adonis_drake.controllers.joint_torque.builder.check_gains", lambda *a, **k: None)
    config = JointTorqueConfig(gains=PdGains(kp={"right_wrist_pronation": 1e6}))  # explicit stiffness unstable
    with pytest.raises(SimulationDivergedError) as info:
        run_macarena("joint-torque", config=config, out=folder, force=True, progress=False)
    assert _snapshot(folder) == before
    partial = tmp_path / "good.partial"
    manifest = _manifest(partial)
    assert manifest["status"] == "diverged" and manifest["ended_at_s"] > 0 and "subtask" in manifest
    assert f"what was computed is in {partial} (status: diverged)" in str(info.value)
    assert len(pd.read_parquet(partial / "log.parquet")) == manifest["log_rows"]


@pytest.mark.parametrize("signum,name,code", [(signal.SIGINT, "Ctrl-C (SIGINT)", 130),
                                              (signal.SIGTERM, "SIGTERM", 143)])
def test_a_signal_during_a_force_run_leaves_the_good_folder_and_an_interrupted_partial(tmp_path, good, signum,
                                                                                          name, code):
    folder, before = good
    long_dance = _dance(tmp_path, duration_s=60.0, name="long.yaml")  # ~2 min simulated, a few s of wall
    # The paper's scenario: its diagram builds at once, so the signal lands in the simulation.
    paper = REPO / "scenarios" / "paper_macarena_joint_torque.yaml"
    process = _cli("run", paper, "--task", long_dance, "--out", folder, "--force")
    partial = tmp_path / "good.partial"
    _wait_for_simulation(partial)
    time.sleep(0.5)  # into the simulation
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == code, err
    assert f"interrupted by {name} at t = " in err and str(partial) in err and "Traceback" not in err
    assert _snapshot(folder) == before
    manifest = _manifest(partial)
    assert manifest["status"] == "interrupted" and manifest["signal"] == name and 0 < manifest["ended_at_s"] < 120
    assert len(pd.read_parquet(partial / "log.parquet")) == manifest["log_rows"]
    # Its tables say what was reached before the cut, as `evaluate --partial` recomputes them.
    assert "cut" in pd.read_csv(partial / "subtasks.csv")["goal_status"].tolist()
    assert evaluate_run_folder(partial, partial=True).notes == [
        "subtasks.reevaluated.csv is identical to the stored subtasks.csv",
        "evaluation.reevaluated.csv is identical to the stored evaluation.csv"]


@pytest.mark.parametrize("second", [signal.SIGINT, signal.SIGTERM])
def test_a_second_signal_while_the_partial_log_is_saved_is_ignored(tmp_path, second):
    """Ctrl-C, then another signal 0.1 s later and a third 0.2 s after that, while the interrupted
    run is still saving its log (tens of thousands of rows): the partial folder keeps a readable log
    of as many rows as its manifest says, and where the run ended."""
    long_dance = _dance(tmp_path, duration_s=60.0, name="long.yaml")
    paper = REPO / "scenarios" / "paper_macarena_joint_torque.yaml"
    folder = tmp_path / "run"
    process = _cli("run", paper, "--task", long_dance, "--out", folder)
    partial = tmp_path / "run.partial"
    _wait_for_simulation(partial)
    time.sleep(2.0)  # a few tens of seconds simulated: the save takes a while
    process.send_signal(signal.SIGINT)
    for _ in range(2):
        time.sleep(0.1)
        process.send_signal(second)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "ignored: saving what was computed before stopping" in err and "Traceback" not in err
    manifest = _manifest(partial)
    assert manifest["status"] == "interrupted" and manifest["ended_at_s"] > 1.0, manifest
    assert len(pd.read_parquet(partial / "log.parquet")) == manifest["log_rows"]


def test_ctrl_c_while_the_tables_are_written_keeps_the_finished_simulation(tmp_path, good, monkeypatch):
    folder, before = good
    original = runs.write_csv_atomic

    def interrupted_at_the_tables(path, frame):
        if path.name == "subtasks.csv":
            raise KeyboardInterrupt
        return original(path, frame)

    monkeypatch.setattr(runs, "write_csv_atomic", interrupted_at_the_tables)
    with pytest.raises(KeyboardInterrupt, match=r"^interrupted by Ctrl-C \(SIGINT\) after the simulation had ended "
                       r"\(t = \d+\.\d{3} s\), while its tables were written; what was computed is in .*good.partial"):
        run_macarena("joint-torque", task_path=_dance(tmp_path), out=folder, force=True, progress=False)
    assert _snapshot(folder) == before
    partial = tmp_path / "good.partial"
    manifest = _manifest(partial)
    assert manifest["status"] == "interrupted" and manifest["simulation"] == "complete"
    rows = len(pd.read_parquet(partial / "log.parquet"))
    assert rows == manifest["log_rows"] == len(pd.read_parquet(folder / "log.parquet"))  # the whole dance


# 2. One writer per folder.

def test_a_second_run_into_a_busy_folder_stops_at_once(tmp_path):
    folder = tmp_path / "busy"
    first = _cli("run", "--controller", "joint-torque", "--task", _dance(tmp_path, duration_s=20.0), "--out", folder)
    _wait_for(tmp_path / "busy.partial" / "manifest.json")
    start = time.monotonic()
    second = _cli("run", "--controller", "joint-torque", "--task", _dance(tmp_path), "--out", folder, "--force")
    _, err = second.communicate(timeout=60)
    assert second.returncode == 2 and f"another run (pid {first.pid}) is using this folder" in err, err
    assert time.monotonic() - start < 20  # refused before simulating, not after
    _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert _manifest(folder)["status"] == "complete" and not (tmp_path / "busy.partial").exists()


# 3-4. evaluate reads the folder alone, checks it, and refuses what it cannot trust.

def test_evaluate_after_the_dance_was_edited_uses_the_stored_copy_and_says_so(tmp_path):
    dance = _dance(tmp_path)
    folder = tmp_path / "run"
    run_macarena("joint-torque", task_path=dance, out=folder, progress=False)
    stored = _snapshot(folder)
    dance.write_text(dance.read_text().replace("duration_s: 0.57", "duration_s: 0.9"))
    result = evaluate_run_folder(folder)
    assert any(f"{dance} has changed since this run" in n for n in result.notes)
    assert (folder / "subtasks.reevaluated.csv").read_bytes() == stored["subtasks.csv"]
    assert (folder / "evaluation.reevaluated.csv").read_bytes() == stored["evaluation.csv"]
    assert {k: v for k, v in _snapshot(folder).items() if "reevaluated" not in k} == stored  # nothing overwritten
    (folder / "inputs" / "dance.yaml").write_text(dance.read_text())  # the stored copy tampered with
    with pytest.raises(RunFolderError, match="dance.yaml: changed after the run"):
        evaluate_run_folder(folder)


def _break_log(folder: pathlib.Path, how: str) -> None:
    log = folder / "log.parquet"
    frame = pd.read_parquet(log)
    if how == "header only":
        frame = frame.iloc[:0]
    elif how == "truncated":
        frame = frame.iloc[:-100]
    elif how == "nan":
        frame.iloc[50, 3] = float("nan")
    elif how == "time backwards":
        frame.iloc[[40, 41]] = frame.iloc[[41, 40]].to_numpy()
    elif how == "column missing":
        frame = frame.iloc[:, :-30]
    elif how == "not parquet":
        log.write_bytes(b"\xff\xfe\x00garbage\n\x00\x00")
        return
    elif how == "half a subtask":
        frame["subtask"] = frame["subtask"].astype(float)
        frame.loc[frame.index[60], "subtask"] = 2.5
    elif how == "cut short":  # a write that stopped half-way
        log.write_bytes(log.read_bytes()[: log.stat().st_size // 2])
        return
    frame.to_parquet(log, index=False)


def test_evaluate_of_a_folder_from_before_parquet_logs_says_to_rerun_it(good, capsys):
    folder, _ = good
    (folder / "log.parquet").rename(folder / "log.csv")  # the name is enough: the file is not read
    assert main(["evaluate", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "written before run logs were Parquet" in err and str(folder / "inputs" / "scenario.yaml") in err


@pytest.mark.parametrize("how,expect", [
    ("header only", "0 data rows"), ("truncated", "the manifest says the run logged"),
    ("nan", "expected a finite number, got an empty cell (NaN)"), ("time backwards", "time_s does not increase"),
    ("column missing", "missing columns"), ("not parquet", "not a readable Parquet log"),
    ("cut short", "not a readable Parquet log"),
    ("half a subtask", "column subtask, row 60: expected one of the dance's subtask ids"),
])
def test_evaluate_refuses_a_broken_log_with_exit_2(good, how, expect, capsys):
    folder, _ = good
    _break_log(folder, how)
    assert main(["evaluate", str(folder)]) == 2
    err = capsys.readouterr().err
    assert expect in err and str(folder / "log.parquet") in err and "Traceback" not in err


@pytest.mark.parametrize("manifest,expect", [
    (None, "not a run folder (no manifest.json)"), ("{not json", "not a readable JSON manifest"),
    ("[1, 2]", "expected a JSON object"),
])
def test_evaluate_refuses_a_missing_or_malformed_manifest(good, manifest, expect, capsys):
    folder, _ = good
    if manifest is None:
        (folder / "manifest.json").unlink()
    else:
        (folder / "manifest.json").write_text(manifest)
    assert main(["evaluate", str(folder)]) == 2
    assert expect in capsys.readouterr().err


@pytest.mark.parametrize("edit,expect", [
    ({"controller": "dancer"}, "controller: expected one of"),
    ({"controller": "force-field"}, "controller: 'force-field', but the run's stored scenario"),
    ({"inputs": {"inputs/dance.yaml": 5}}, "inputs.inputs/dance.yaml: expected {sha256, source}"),
    ({"log_rows": "16226"}, "log_rows: expected the whole number of rows logged, got '16226'"),
    ({"log_rows": None}, "log_rows: missing"),
    ({"controls_palm_orientation": "yes"}, "controls_palm_orientation: expected true or false"),
    ({"not_applicable": [2.5]}, "not_applicable: expected a list of subtask ids"),
    ({"via_points_W": {"6": [[0.1, 0.2]]}}, "via_points_W: expected {subtask id: [[x, y, z], ...]}"),
    ({"final_targets_W": {"13": {"right": "here"}}}, "final_targets_W: expected null or"),
])
def test_evaluate_refuses_an_edited_manifest_naming_the_field(good, edit, expect, capsys):
    """A manifest edited by hand (a field of the wrong type, removed, or another controller's name) is
    refused, not evaluated on a guess (a log cut to fewer rows passed when log_rows was text)."""
    folder, _ = good
    manifest = json.loads((folder / "manifest.json").read_text())
    for key, value in edit.items():
        if value is None:
            del manifest[key]
        else:
            manifest[key] = value
    (folder / "manifest.json").write_text(json.dumps(manifest))
    _break_log(folder, "truncated")  # that it is refused is the manifest's doing, not the log's
    assert main(["evaluate", str(folder)]) == 2
    err = capsys.readouterr().err
    assert expect in err and "Traceback" not in err, err


def test_evaluate_refuses_a_partial_folder_unless_asked_and_force_writes_over(tmp_path, good, monkeypatch):
    folder, before = good
    monkeypatch.setattr("adonis_drake.controllers.joint_torque.builder.check_gains", lambda *a, **k: None)
    config = JointTorqueConfig(gains=PdGains(kp={"right_wrist_pronation": 1e6}))  # explicit stiffness unstable
    with pytest.raises(SimulationDivergedError):
        run_macarena("joint-torque", config=config, out=tmp_path / "bad", progress=False)
    with pytest.raises(RunFolderError, match="did not complete .status diverged"):
        evaluate_run_folder(tmp_path / "bad.partial")
    assert evaluate_run_folder(tmp_path / "bad.partial", partial=True).written
    (folder / "subtasks.csv").write_text("stale\n")
    result = evaluate_run_folder(folder, force=True)
    assert result.written == [folder / "subtasks.csv", folder / "evaluation.csv"]
    assert (folder / "subtasks.csv").read_bytes() == before["subtasks.csv"]


@pytest.mark.parametrize("controller", ["joint-torque", "force-field"])
def test_evaluate_partial_marks_the_cut_step_and_the_steps_never_started(tmp_path, controller):
    """A run of three steps whose log ends in the middle of the second, as an interrupted run's does
    (its manifest says so and counts the rows): the first is judged as it was, the second is `cut`
    and not reached, the third `not started` (the force field's steps never reached were `not
    applicable`, the cut step of the joint torque `reached`)."""
    folder = tmp_path / "run"
    run_macarena(controller, task_path=_dance(tmp_path, ids=(1, 2, 5)), out=folder, progress=False)
    stored = pd.read_csv(folder / "subtasks.csv")
    frame = pd.read_parquet(folder / "log.parquet")
    second = frame.index[frame["subtask"] == 2]
    frame = frame.iloc[:second[len(second) // 2]]
    frame.to_parquet(folder / "log.parquet", index=False)
    manifest = _manifest(folder)
    manifest.update(status="interrupted", log_rows=len(frame))
    (folder / "manifest.json").write_text(json.dumps(manifest))
    table = evaluate_run_folder(folder, partial=True).subtasks.set_index("subtask")
    assert table.loc[1, "goal_status"] == stored.set_index("subtask").loc[1, "goal_status"]
    assert table.loc[2, "goal_status"] == "cut" and not table.loc[2, "reached"]
    assert table.loc[5, "goal_status"] == "not started" and table.loc[5, "applicable"]


# 5. --force leaves nothing of the old run.

def test_force_leaves_no_file_of_the_previous_run(tmp_path, good):
    folder, before = good
    (folder / "stale_from_another_controller.csv").write_text("old\n")
    run_macarena("joint-torque", task_path=_dance(tmp_path), out=folder, force=True, progress=False)
    assert set(_snapshot(folder)) == set(before)


def test_evaluate_of_an_edited_table_says_which_cells_differ_and_exits_1(good, capsys):
    folder, _ = good
    assert main(["evaluate", str(folder)]) == 0  # untouched
    table = pd.read_csv(folder / "subtasks.csv")
    stored = table.loc[table["subtask"] == 2, "jerk_m2_s5"].iloc[0]
    table.loc[table["subtask"] == 2, "jerk_m2_s5"] = stored / 2  # a reading made to look better
    table.to_csv(folder / "subtasks.csv", index=False, lineterminator="\n")
    capsys.readouterr()
    assert main(["evaluate", str(folder)]) == 1
    out = capsys.readouterr().out
    assert "subtasks.reevaluated.csv is DIFFERENT from the stored subtasks.csv: jerk_m2_s5 of subtask 2: " in out
    assert f"{float(stored)!r} recomputed" in out and "evaluation.reevaluated.csv is identical" in out, out


def test_ctrl_c_of_evaluate_says_what_it_was_doing(good, monkeypatch, capsys):
    folder, before = good

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("adonis_drake.app.reevaluate.evaluate", interrupted)
    assert main(["evaluate", str(folder)]) == 130
    assert capsys.readouterr().err == (f"adonis-drake: interrupted by Ctrl-C (SIGINT) while evaluating {folder} "
                                       f"(each table is written whole or not at all)\n")
    assert _snapshot(folder) == before


def test_evaluate_on_a_full_disk_is_a_clear_error(good, monkeypatch, capsys):
    folder, before = good

    def full(path, frame):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr("adonis_drake.app.reevaluate.write_csv_atomic", full)
    assert main(["evaluate", str(folder)]) == 2
    err = capsys.readouterr().err
    assert f"{folder / 'subtasks.reevaluated.csv'}: cannot be written (No space left on device)" in err
    assert "Traceback" not in err and _snapshot(folder) == before


def test_evaluate_of_a_folder_in_use_says_to_wait_not_to_choose_an_out(good):
    folder, _ = good
    lock = FolderLock(folder)
    lock.acquire()
    try:
        with pytest.raises(RunFolderError, match=rf"another run \(pid {os.getpid()}\) is using this folder") as info:
            evaluate_run_folder(folder)
    finally:
        lock.release()
    assert str(info.value).endswith("wait for it to finish") and "--out" not in str(info.value)


def test_a_lock_taken_the_moment_before_names_its_holder(tmp_path):
    """The holder writes its pid just after taking the lock; one that looks in between waits for it
    (one race in five reported "pid unknown")."""
    import threading

    from adonis_drake.app.run_folder import _holder

    fd = os.open(tmp_path / "x.lock", os.O_RDWR | os.O_CREAT, 0o644)
    writer = threading.Timer(0.05, lambda: os.pwrite(fd, b"4242", 0))
    writer.start()
    try:
        assert _holder(fd) == "4242"
    finally:
        writer.join()
        os.close(fd)


def test_no_space_for_the_lock_files_pid_is_a_clear_error_and_drops_the_lock(tmp_path, monkeypatch):
    def full(fd, data, offset):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("adonis_drake.app.run_folder.os.pwrite", full)
    with pytest.raises(RunFolderError, match=r"cannot write the lock file .*run.lock: No space left on device"):
        FolderLock(tmp_path / "run").acquire()
    monkeypatch.undo()
    lock = FolderLock(tmp_path / "run")
    lock.acquire()  # nothing holds it
    lock.release()


def _staged_run(target: pathlib.Path, **kwargs) -> None:
    """A run folder written through the staging folder (no simulation)."""
    with StagedRunFolder(target, **kwargs) as staging:
        (staging.path / "log.parquet").write_text("a log")


def test_an_old_folder_whose_deletion_was_killed_is_deleted_by_the_next_run(tmp_path):
    target = tmp_path / "run"
    _staged_run(target)
    left = tmp_path / ".run.replaced-4242"  # a --force run killed while it deleted the old folder
    (left / "deep").mkdir(parents=True)
    (left / "deep" / "log.parquet").write_text("the old log")
    _staged_run(target, force=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "run.lock"]


def test_an_old_folder_that_cannot_be_deleted_is_named(tmp_path, monkeypatch, capsys):
    target = tmp_path / "run"
    _staged_run(target)

    def not_permitted(path, *args, **kwargs):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr("adonis_drake.app.run_folder.shutil.rmtree", not_permitted)
    _staged_run(target, force=True)
    old = next(tmp_path.glob(".run.replaced-*"))
    err = capsys.readouterr().err
    assert f"warning: {old}, the folder {target} replaced, cannot be deleted (Permission denied" in err


def test_an_earlier_partial_folder_is_described_and_replaced_only_with_force(tmp_path):
    folder, partial = tmp_path / "fresh", tmp_path / "fresh.partial"
    partial.mkdir()
    (partial / "manifest.json").write_text(json.dumps({"status": "running", "pid": 999999}))
    (partial / ".log.parquet.abc.tmp").write_text("a killed write")
    with pytest.raises(RunFolderError, match=r"status running, but its process \(pid 999999\) is gone: it was killed"):
        run_macarena("joint-torque", task_path=_dance(tmp_path), out=folder, force=False)
    run_macarena("joint-torque", task_path=_dance(tmp_path), out=folder, force=True, progress=False)
    assert not partial.exists() and _manifest(folder)["status"] == "complete"
    assert not any(p.name.endswith(".tmp") for p in folder.iterdir())


# 8. User-caused failures: exit 2, a message naming the file or folder, no traceback.

def test_user_caused_failures_exit_2_without_a_traceback(tmp_path, capsys):
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    latin1 = tmp_path / "latin1.yaml"
    latin1.write_bytes(DEFAULT_TASK_PATH.read_bytes().replace(b"Extend right", b"Extend r\xe9ght"))
    huge = tmp_path / "huge.yaml"
    huge.write_text(DEFAULT_TASK_PATH.read_text().replace("duration_s: 0.57", "duration_s: 1e9"))
    short = tmp_path / "short.yaml"
    short.write_text(DEFAULT_TASK_PATH.read_text().replace("duration_s: 0.70", "duration_s: 0.0004", 1))
    scenarios = {}
    for name, text in {"empty_dance": 'dance_path: ""\ncontroller: !JointTorqueConfig {}\n',
                       "no_dance": "dance_path: nowhere.yaml\ncontroller: !JointTorqueConfig {}\n",
                       "untagged": f"dance_path: {DEFAULT_TASK_PATH}\ncontroller: {{}}\n",
                       "no_postures": f"dance_path: {DEFAULT_TASK_PATH}\ncontroller: !JointTorqueConfig\n"
                                      f"  postures_path: nope.yaml\n",
                       "empty_cell": f"dance_path: {DEFAULT_TASK_PATH}\ncontroller: !JointTorqueConfig {{}}\n"
                                     f"timing: {{source: {tmp_path / 'times.csv'}}}\n",
                       **{f"stiff_{tag}": f"dance_path: {DEFAULT_TASK_PATH}\ncontroller: !{tag}\n"
                                          f"  postures_path: {REPO / 'tasks' / 'macarena_joint_torque.yaml'}\n"
                                          f"  {field}:\n    kp: {{waist_rotation: 1.0e7}}\n"
                          for tag, field in (("JointTorqueConfig", "gains"), ("ForceFieldConfig", "servo_gains"),
                                             ("OperationalSpaceConfig", "servo_gains"))}}.items():
        scenarios[name] = tmp_path / f"{name}.yaml"
        scenarios[name].write_text(text)
    (tmp_path / "times.csv").write_text("subtask,duration_s\n1,0.7\n2,\n")
    cases = [
        *((["run", str(scenarios[f"stiff_{tag}"]), "--out", str(tmp_path / "o")],
           f"controller.{field}.kp (line 5): outside the stability bound of explicit stiffness")
          for tag, field in (("JointTorqueConfig", "gains"), ("ForceFieldConfig", "servo_gains"),
                             ("OperationalSpaceConfig", "servo_gains"))),
        (["run", str(scenarios["empty_cell"]), "--out", str(tmp_path / "o")],
         f"timing.source (line 3): expected 'human' or a CSV file with columns subtask, duration_s; "
         f"{tmp_path / 'times.csv'}, line 3: subtask '2', duration_s empty"),
        (["run", str(scenarios["empty_dance"]), "--out", str(tmp_path / "o")],
         "empty_dance.yaml: dance_path (line 1): empty; expected the path of a file"),
        (["run", str(scenarios["no_dance"]), "--out", str(tmp_path / "o")],
         f"no_dance.yaml: dance_path (line 1): {tmp_path / 'nowhere.yaml'}: no such file"),
        (["run", str(scenarios["untagged"]), "--out", str(tmp_path / "o")],
         "untagged.yaml: controller (line 2): expected one of the tags !JointTorqueConfig"),
        (["run", str(scenarios["no_postures"]), "--out", str(tmp_path / "o")],
         f"no_postures.yaml: controller.postures_path (line 3): {tmp_path / 'nope.yaml'}: no such file"),
        (["run", "--controller", "joint-torque", "--out", str(a_file)], "exists and is not a folder"),
        (["run", "--controller", "joint-torque", "--out", "/proc/adonis/run"], "cannot create /proc/adonis"),
        (["run", "--controller", "joint-torque", "--task", str(tmp_path), "--out", str(tmp_path / "o")],
         "not a regular file"),
        (["run", "--controller", "joint-torque", "--task", str(latin1), "--out", str(tmp_path / "o")],
         "not UTF-8 text: byte 0xe9"),
        (["run", "--controller", "joint-torque", "--task", str(huge), "--out", str(tmp_path / "o")],
         "huge.yaml: subtasks[1].duration_s (line 23): step 2 lasts 1e+09 s, longer than a run may last (300 s"),
        (["run", "--controller", "joint-torque", "--max-simulated-s", "nan"],
         "run --max-simulated-s: expected a finite"),
        (["run", "--controller", "joint-torque", "--max-log-rows", "0"], "run --max-log-rows: expected a finite"),
        (["run", "--controller", "joint-torque", "--task", str(short), "--out", str(tmp_path / "o")],
         "short.yaml: subtasks[0].duration_s (line 11): step 1 lasts 0.0004 s, less than one plant step (0.001 s)"),
        (["run", "--controller", "joint-torque", "--max-log-rows", "1000", "--out", str(tmp_path / "o")],
         "the limit is 1000 rows"),
        (["bench", "--runs", "0"], "expected at least 1"),
        (["bench", "--runs", "1", "--out", "/proc/adonis/bench.json"], "cannot write there"),
        (["evaluate", str(tmp_path / "nope")], "no such run folder"),
        (["optimize", str(REPO / "scenarios" / "search_joint_torque.yaml"), "--budget", "1", "--out", str(a_file)],
         f"--out {a_file}: exists and is not a folder"),
        (["optimize", str(REPO / "scenarios" / "search_joint_torque.yaml"), "--budget", "1",
          "--scheduler", "not-an-address", "--out", str(tmp_path / "search")], "not a scheduler address (e.g. tcp://"),
        (["diagram", "--dot-only", "--out", str(a_file)], f"--out {a_file}: exists and is not a folder"),
    ]
    for argv, expect in cases:
        start = time.monotonic()
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("adonis-drake: error: ") and expect in err and "Traceback" not in err, (argv, err)
        assert time.monotonic() - start < 5, argv  # refused up front, nothing simulated
    assert not (tmp_path / "o").exists()


@contextlib.contextmanager
def _tmpfs(mount: pathlib.Path, options: str):
    """A tmpfs mounted at `mount` for the test's length, or None where mounting is not allowed
    (not root, or a container without the right)."""
    mount.mkdir()
    mounted = os.geteuid() == 0 and subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(mount)],
                                                   capture_output=True).returncode == 0
    try:
        yield mount if mounted else None
    finally:
        if mounted:
            subprocess.run(["umount", str(mount)], check=True)


def _limit_file_size():
    """In the child: files may not grow past 300 kB (writes then fail with EFBIG; Python ignores
    SIGXFSZ), the way a nearly full disk refuses them."""
    import resource

    resource.setrlimit(resource.RLIMIT_FSIZE, (300_000, 300_000))


def test_a_full_disk_is_a_clear_error_and_keeps_the_partial_folder(tmp_path):
    """On a 400 kB tmpfs where one can be mounted, else under a 300 kB file-size limit: either way
    the log's write fails part-way, and the run says so and keeps its partial folder."""
    with _tmpfs(tmp_path / "small", "size=400k") as mount:
        out = (mount or tmp_path) / "run"
        process = _cli("run", "--controller", "joint-torque", "--out", out,
                       preexec_fn=None if mount else _limit_file_size)
        _, err = process.communicate(timeout=120)
        reason = "No space left on device" if mount else "File too large"
        assert process.returncode == 2 and reason in err, err
        assert str(partial_path(out)) in err and "Traceback" not in err
        assert not out.exists() and partial_path(out).is_dir()
        manifest = _manifest(partial_path(out))
        assert manifest["status"] == "failed" and f"{reason}: {partial_path(out)}" in manifest["message"], manifest
        assert manifest["simulation"] == "complete"  # it failed writing the tables of a finished simulation


def test_an_interruption_without_a_message_still_says_what_happened(monkeypatch, capsys):
    def interrupted(args):
        raise KeyboardInterrupt  # as Python raises it on Ctrl-C: no message

    monkeypatch.setattr("adonis_drake.app.cli._cmd_model", interrupted)
    assert main(["model"]) == 130
    assert capsys.readouterr().err == "adonis-drake: interrupted by Ctrl-C (SIGINT)\n"


SEARCH_SCENARIO = str(REPO / "scenarios" / "search_joint_torque.yaml")


@pytest.mark.parametrize("command", [["run", "--controller", "joint-torque"],
                                     ["optimize", SEARCH_SCENARIO, "--budget", "1"], ["diagram", "--dot-only"]])
def test_a_read_only_out_is_a_clear_error_before_any_work(tmp_path, capsys, command):
    """A read-only tmpfs for root (whom permissions do not stop), a mode-555 folder for anyone else."""
    with _tmpfs(tmp_path / "ro", "size=1m,ro") as mount:
        folder = mount or tmp_path / "ro"
        if mount is None:
            folder.chmod(0o555)
        try:
            assert main([*command, "--out", str(folder / "out")]) == 2
        finally:
            if mount is None:
                folder.chmod(0o755)
        err = capsys.readouterr().err
        assert str(folder / "out") in err and "Traceback" not in err
        assert "Read-only file system" in err or (os.geteuid() != 0 and "Permission denied" in err), err


# 10. hold --duration.

@pytest.mark.parametrize("duration", ["-1", "0", "nan", "inf", "1e9"])
def test_hold_refuses_a_duration_that_is_not_a_positive_finite_time(tmp_path, duration, capsys):
    assert main(["hold", "--duration", duration, "--out", str(tmp_path / "h")]) == 2
    assert "hold --duration: expected a finite time" in capsys.readouterr().err
    assert not (tmp_path / "h").exists()


# 11. The dance and the plans are checked against each other before simulating.

def test_the_dance_and_the_plans_are_cross_checked_before_simulating(tmp_path):
    text = DEFAULT_TASK_PATH.read_text()
    swapped = text.replace("id: 5", "id: X").replace("id: 6", "id: 5").replace("id: X", "id: 6")
    (tmp_path / "ids.yaml").write_text(swapped)
    with pytest.raises(TaskError, match="subtask ids must ascend; 5 comes after 6"):
        run_macarena("joint-torque", task_path=tmp_path / "ids.yaml")
    goals = (text.replace("landmark: left_shoulder_top", "landmark: X")
             .replace("landmark: right_shoulder_top", "landmark: left_shoulder_top")
             .replace("landmark: X", "landmark: right_shoulder_top"))
    (tmp_path / "goals.yaml").write_text(goals)
    with pytest.raises(TaskError, match=r"postures\[subtask 5\]: puts the right palm \d+\.\d cm from subtask 5's goal"):
        run_macarena("joint-torque", task_path=tmp_path / "goals.yaml")
    inside = text.replace("landmark: left_shoulder_top, offset_T_m: [0.0, 0.0, 0.02]",
                          "landmark: left_shoulder_top, offset_T_m: [0.0, 0.0, -0.06]")
    (tmp_path / "inside.yaml").write_text(inside)
    for name in ("joint-torque", "force-field"):
        with pytest.raises(TaskError, match=r"the target is \d\.\d cm inside the adonis::left_upper_arm"):
            run_macarena(name, task_path=tmp_path / "inside.yaml")


def test_interrupt_messages_name_the_signal_time_and_subtask():
    import numpy as np

    from adonis_drake.evaluation.run_log import RunLog

    log = RunLog(time_s=np.array([0.0, 1.25]), q=np.zeros((2, 20)), v=np.zeros((2, 20)), subtask=np.array([0, 3]),
                 p_W_palm={}, v_W_palm={})
    assert str(KeyboardInterruptWithLog(log, "SIGTERM")) == "interrupted by SIGTERM at t = 1.250 s (subtask 3)"
    assert not math.isnan(KeyboardInterruptWithLog(log).manifest_fields["ended_at_s"])


# A run that would only repeat itself is kept by `reproduce --force` (app.reuse), and only then.

def test_a_run_folder_stands_for_its_rerun_only_while_nothing_that_shapes_it_changed(good):
    folder, files = good
    manifest = _manifest(folder)
    same = (manifest["input_sha256"], code_hash())
    assert why_not_kept(folder, *same) is None
    assert why_not_kept(folder, "0" * 64, same[1]) == "its inputs changed"
    assert why_not_kept(folder, same[0], "0" * 64) == "its code changed"
    assert why_not_kept(folder.parent / "nothing", *same) == "no earlier run"
    edits = {"versions": ({"drake": "0.0.0"}, "its versions changed"),
             "status": ("interrupted", "the earlier run did not complete (status: interrupted)"),
             "code_sha256": (None, "its manifest records no code")}
    for field, (value, why) in edits.items():
        (folder / "manifest.json").write_text(json.dumps({**manifest, field: value}))
        assert why_not_kept(folder, *same) == why, field
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with (folder / "log.parquet").open("ab") as log:
        log.write(b"\0")
    assert why_not_kept(folder, *same) == "its log.parquet is not the file the run wrote"
    (folder / "log.parquet").write_bytes(files["log.parquet"])
    assert why_not_kept(folder, *same) is None
    (folder / "subtasks.csv").unlink()
    assert why_not_kept(folder, *same) == "its subtasks.csv is missing"


def test_the_code_hash_covers_every_code_model_and_plan_file_and_nothing_else(tmp_path):
    for name in ("adonis_drake/a.py", "models/adonis.urdf", "data/plans/p.npz", "adonis_drake/__pycache__/a.pyc",
                 "tasks/dance.yaml"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x")
    before = code_hash(tmp_path)
    for ignored in ("adonis_drake/__pycache__/a.pyc", "tasks/dance.yaml"):  # a dance is a run's input, not code
        (tmp_path / ignored).write_text("y")
        assert code_hash(tmp_path) == before, ignored
    for shaping in ("adonis_drake/a.py", "models/adonis.urdf", "data/plans/p.npz"):
        (tmp_path / shaping).write_text("y")
        assert code_hash(tmp_path) != before, shaping
        before = code_hash(tmp_path)
