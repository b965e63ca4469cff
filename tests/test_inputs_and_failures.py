"""Bad input fails early and clearly; failures keep what was computed; runs repeat bit for bit."""

import dataclasses
import filecmp
import math
import pathlib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adonis_drake.app.cli import main
from adonis_drake.app.reevaluate import evaluate_run_folder
from adonis_drake.app.runs import run_macarena, run_scenario
from adonis_drake.controllers.force_field import ForceFieldConfig
from adonis_drake.controllers.joint_torque import JointTorqueConfig
from adonis_drake.controllers.servos import PdGains
from adonis_drake.model import make_adonis_diagram
from adonis_drake.sim import simulate
from adonis_drake.sim.playback import make_local_meshcat
from adonis_drake.sim.scenario import scenario_for
from adonis_drake.sim.simulate import KeyboardInterruptWithLog, SimulationDivergedError
from adonis_drake.tasks import DEFAULT_TASK_PATH, TaskError, load_task, model_limits_deg

DANCE = DEFAULT_TASK_PATH.read_text()
LINES = DANCE.splitlines()


@pytest.fixture(scope="module")
def limits():
    _, adonis = make_adonis_diagram()
    return model_limits_deg(adonis)


_replacements = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from([".nan", ".inf", "-.inf", "abc", "[1, 2]", "{}", "''", "-1", "0", "1e9", "null", "[", "}", ":"]),
    st.text(alphabet="abcxyz_:-[]{}0123456789 .", max_size=12),
)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(line=st.integers(0, len(LINES) - 1), action=st.sampled_from(["delete", "replace_value", "replace_key",
                                                                      "duplicate", "truncate"]),
       new=_replacements)
def test_any_mutation_of_the_dance_loads_or_raises_task_error(tmp_path, limits, line, action, new):
    lines = list(LINES)
    text = lines[line]
    if action == "delete":
        del lines[line]
    elif action == "duplicate":
        lines.insert(line, text)
    elif action == "truncate":
        lines[line] = text[: len(text) // 2]
    elif ":" in text:
        key, _, value = text.partition(":")
        indent = key[: len(key) - len(key.lstrip())]
        lines[line] = f"{key}: {new}" if action == "replace_value" else f"{indent}{new}:{value}"
    else:
        lines[line] = new
    path = tmp_path / "mutated.yaml"
    path.write_text("\n".join(lines) + "\n")
    try:
        task = load_task(path, limits_deg=limits)
    except TaskError as e:
        assert str(path) in str(e)
    else:
        # It loaded: then it is the dance the text says (checked against a plain YAML parse), not
        # a silently altered one.
        import yaml

        raw = yaml.safe_load(path.read_text())
        assert [s.id for s in task.subtasks] == [d["id"] for d in raw["subtasks"]]
        assert [s.hand for s in task.subtasks] == [d["hand"] for d in raw["subtasks"]]
        assert [s.duration_s for s in task.subtasks] == [float(d["duration_s"]) for d in raw["subtasks"]]


def test_gains_outside_the_stability_bound_or_negative_are_refused_before_simulating(tmp_path):
    for gains, expect in ((PdGains(kp={"right_wrist_pronation": 1e6}), "stability bound"),
                          (PdGains(kp={"right_elbow_flexion": -1.0}), ">= 0"),
                          (PdGains(kd={"left_elbow_flexion": math.nan}), ">= 0"),
                          (PdGains(kp={"right_elbo": 1.0}), "unknown joint")):
        with pytest.raises(TaskError, match=expect):
            run_macarena("joint-torque", config=JointTorqueConfig(gains=gains), out=tmp_path / "x")
        assert not (tmp_path / "x").exists()  # nothing written, nothing simulated


def test_unreachable_target_is_refused_with_the_distance_the_reach_and_where_to_move_it(tmp_path):
    """The refusal says how far the target is, how far the arm reaches, and where to put it: on the
    line to the shoulder, 5 cm inside the reach; that suggestion, written into the dance, plans."""
    path = tmp_path / "far.yaml"
    path.write_text(DANCE.replace("landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]",
                                  "landmark: right_hip, offset_T_m: [0.9, -0.02, 0.0]"))
    with pytest.raises(TaskError, match=r"cannot reach its target: \d.\d+ m from the shoulder, the arm reaches "
                       r"\d.\d+ m; move it \d+.\d cm toward the right shoulder, e.g. offset_T_m: "
                       r"\[(-?\d.\d\d, ){2}-?\d.\d\d\] \(torso frame, from right_hip\)") as info:
        run_macarena("joint-torque", task_path=path)
    assert main(["run", "--controller", "joint-torque", "--task", str(path), "--out", str(tmp_path / "o")]) == 2
    suggested = str(info.value).split("offset_T_m: ")[1].split(" (")[0]
    near = tmp_path / "near.yaml"
    near.write_text(DANCE.replace("landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]",
                                  f"landmark: right_hip, offset_T_m: {suggested}"))
    from adonis_drake.model import make_adonis_diagram
    from adonis_drake.tasks import load_task
    from adonis_drake.tasks.validation import check_reachability

    check_reachability(load_task(near), make_adonis_diagram()[1], near)  # within reach now


def test_divergence_stops_with_time_and_subtask_and_keeps_the_log(tmp_path, monkeypatch):
    # kp = 1e6 N m/rad on a wrist (dt^2 lambda_max(M^-1 Kp) ~ 600, the explicit limit is 4): the
    # servo chatters at its effort limit and the joint speed runs away. The gain check would
    # refuse it, so it is switched off here to reach the run-time detector.
    monkeypatch.setattr("adonis_drake.controllers.joint_torque.builder.check_gains", lambda *args, **kwargs: None)
    config = JointTorqueConfig(gains=PdGains(kp={"right_wrist_pronation": 1e6}))
    with pytest.raises(SimulationDivergedError, match=r"at t = \d+\.\d+ s.*\(subtask \d+\)") as info:
        run_macarena("joint-torque", config=config, out=tmp_path / "div", progress=False)
    assert (tmp_path / "div.partial" / "log.parquet").is_file() and "what was computed is in" in str(info.value)
    assert not (tmp_path / "div").exists()
    assert len(info.value.log.time_s) > 10


def test_ctrl_c_saves_the_log_so_far_in_the_partial_folder(tmp_path, monkeypatch):
    original = simulate.RunMonitor.__call__

    def interrupting(self, context):
        if context.get_time() >= 0.5:
            raise KeyboardInterrupt  # as Ctrl-C does, in the first Python code that runs
        return original(self, context)

    monkeypatch.setattr(simulate.RunMonitor, "__call__", interrupting)
    with pytest.raises(KeyboardInterruptWithLog) as info:
        run_macarena("joint-torque", out=tmp_path / "int", progress=False)
    assert (tmp_path / "int.partial" / "log.parquet").is_file() and str(tmp_path / "int.partial") in info.value.args[0]
    assert abs(info.value.log.time_s[-1] - 0.5) < 2e-3


def test_existing_run_folder_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("results")
    assert main(["run", "--controller", "joint-torque", "--out", str(out)]) == 2
    assert (out / "keep.txt").read_text() == "results" and not (out / "log.parquet").exists()


@pytest.mark.slow
def test_the_same_dance_twice_gives_bit_identical_tables(tmp_path):
    for name in ("a", "b"):
        run_macarena("joint-torque", out=tmp_path / name, progress=False)
    for file in ("log.parquet", "subtasks.csv"):
        assert filecmp.cmp(tmp_path / "a" / file, tmp_path / "b" / file, shallow=False), file
    # The tables are recomputed from the saved log alone, identically.
    before = (tmp_path / "a" / "subtasks.csv").read_bytes()
    evaluate_run_folder(tmp_path / "a")
    assert (tmp_path / "a" / "subtasks.csv").read_bytes() == before


@pytest.mark.slow
def test_force_field_repeats_bit_for_bit(tmp_path):
    """Two runs of the same dance, each in a diagram of its own: the same log to the last bit (four
    subtasks, each hand and a several-point reach; the reproduction's golden tables cover the rest)."""
    scenario = dataclasses.replace(scenario_for("force-field", ForceFieldConfig()), only_subtasks=[1, 2, 5, 6])
    logs = [run_scenario(scenario, progress=False).frame for _ in range(2)]
    assert logs[0].equals(logs[1])


def test_meshcat_listens_on_localhost_only():
    """The server's listening socket, as the kernel lists it, is bound to a loopback address."""
    import re

    meshcat = make_local_meshcat()
    port = int(re.search(r":(\d+)", meshcat.web_url().split("//", 1)[1]).group(1))
    bound = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in pathlib.Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                bound.append(address)
    loopback = {"0100007F", "00000000000000000000000001000000"}  # 127.0.0.1, ::1 (kernel byte order)
    assert bound and set(bound) <= loopback, bound


def test_a_playback_meshcat_does_not_announce_itself_unless_asked(caplog):
    """A recording-only Meshcat (every run's playback) prints no "Meshcat listening" line; one that is
    to be opened live does."""
    with caplog.at_level("INFO", logger="drake"):
        make_local_meshcat()
        assert not [r for r in caplog.records if "Meshcat listening" in r.getMessage()]
        make_local_meshcat(announce=True)
        assert [r for r in caplog.records if "Meshcat listening" in r.getMessage()]


def test_an_interrupted_write_leaves_the_old_file_and_no_fragment(tmp_path, monkeypatch):
    import os

    from adonis_drake.app.files import write_text_atomic

    target = tmp_path / "subtasks.csv"
    target.write_text("old, complete table\n")

    def failing_replace(src, dst):
        raise KeyboardInterrupt  # the moment between writing the temporary file and renaming it

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(KeyboardInterrupt):
        write_text_atomic(target, "new table\n" * 1000)
    assert target.read_text() == "old, complete table\n"
    assert [p.name for p in tmp_path.iterdir()] == ["subtasks.csv"]


def test_manifest_records_what_is_needed_to_redo_the_run(tmp_path):
    import json

    run_macarena("joint-torque", out=tmp_path / "m", progress=False)
    manifest = json.loads((tmp_path / "m" / "manifest.json").read_text())
    assert {"python", "drake", "numpy", "pandas", "adonis_drake"} <= set(manifest["versions"])
    assert {"git_commit", "command_line", "config", "task", "task_path", "input_sha256"} <= set(manifest)
    assert len(manifest["input_sha256"]) == 64 and len(manifest["task"]["subtasks"]) == 12
    assert manifest["config"]["gains"]["type_kp"]["elbow_flexion"] > 0
