"""`adonis-drake optimize`: a tiny search on a two-worker LocalCluster lowers the cost below the
scenario's own setting; a search killed mid-way resumes with every finished trial kept; a worker
that dies fails its trial, not the search; bad search blocks are refused before any trial."""

import os
import re
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

from adonis_drake.app.optimize import SearchError, optimize, search_client
from adonis_drake.model import REPO_ROOT
from adonis_drake.tasks import TaskError

pytestmark = pytest.mark.slow

# The paper's dance and control points (no IK plan), subtask 5 alone: a trial is ~1 s.
SEARCH = f"""dance_path: {REPO_ROOT / 'tasks' / 'macarena.yaml'}
controller: !ForceFieldConfig
  via_tolerance_m: 0.06
search:
  parameters:
    - {{name: controller.reach_time_s, low: 0.5, high: 2.0}}
    - {{name: controller.bell_floor, low: 0.05, high: 0.4}}
  subtasks: [5]
  sampler: tpe
"""


def _scenario(tmp_path, text: str = SEARCH):
    path = tmp_path / "search.yaml"
    path.write_text(text)
    return path


def test_a_tiny_search_on_two_workers_lowers_the_cost_below_its_start(tmp_path):
    result = optimize(_scenario(tmp_path), budget=6, out=tmp_path / "out", workers=2, seed=1, progress=False)
    trials = pd.read_csv(tmp_path / "out" / "trials.csv")
    assert len(trials) == 6 and (trials["state"] == "COMPLETE").all()
    assert trials.loc[trials.trial == 0, "param_controller.reach_time_s"].item() == 1.0  # the start: the scenario's
    assert result.best_cost < result.start_cost == trials.loc[trials.trial == 0, "cost"].item()
    for name in ("best_scenario.yaml", "convergence.png", "study.db"):
        assert (tmp_path / "out" / name).is_file(), name
    best = (tmp_path / "out" / "best_scenario.yaml").read_text()
    assert f"reach_time_s: {result.best_values['controller.reach_time_s']!r}" in best


def test_a_local_search_listens_on_loopback_only():
    """The LocalCluster's scheduler, dashboard, nanny and worker: every listening socket of this
    process and its children is on 127.0.0.0/8 (psutil's view, as `ss -ltn` shows it)."""
    import ipaddress
    import os

    import psutil

    client = search_client(None, 1)
    try:
        pids = {os.getpid(), *(p.pid for p in psutil.Process().children(recursive=True))}
        listening = [c.laddr for c in psutil.net_connections("inet")
                     if c.status == psutil.CONN_LISTEN and c.pid in pids]
    finally:
        client.close()
        client.cluster.close()
    assert len(listening) >= 3, listening  # the scheduler, its dashboard, a worker (at least)
    assert all(ipaddress.ip_address(a.ip).is_loopback for a in listening), listening


def test_a_killed_search_resumes_with_every_finished_trial_kept(tmp_path):
    import optuna

    path, out = _scenario(tmp_path), tmp_path / "out"
    command = [sys.executable, "-m", "adonis_drake.app.cli", "optimize", str(path), "--budget", "6", "--out", str(out),
               "--seed", "2"]
    err = tmp_path / "search.err"  # what the search said, shown if it finished too few trials
    with err.open("w") as stderr:
        process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=stderr)
    storage = f"sqlite:///{out / 'study.db'}"
    deadline = time.monotonic() + 240
    before = []
    while time.monotonic() < deadline and process.poll() is None:
        time.sleep(1.0)
        if (out / "study.db").exists():
            try:
                trials = optuna.load_study(study_name="search", storage=storage).trials
            except Exception:  # the study is being created
                continue
            before = [(t.number, t.params, t.values) for t in trials if t.state.name == "COMPLETE"]
            if len(before) >= 2:
                break
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:  # the search and its workers had already ended
        pass
    returncode = process.wait()
    assert 2 <= len(before) < 6, f"exit {returncode}; the search said:\n{err.read_text()[-3000:]}"
    optimize(path, budget=6, out=out, seed=2, resume=True, progress=False)
    after = {t.number: (t.params, t.values, t.state.name)
             for t in optuna.load_study(study_name="search", storage=storage).trials}
    assert sum(state in ("COMPLETE", "FAIL") for _, _, state in after.values()) >= 6
    for number, params, values in before:
        assert after[number][:2] == (params, values)


def test_ctrl_c_of_a_search_on_two_workers_says_so_without_a_traceback(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group: the workers leave it to the main process,
    which stops the search and says so (each worker printed a KeyboardInterrupt or CancelledError
    traceback, and the main process only "adonis-drake:")."""
    import optuna

    path, out = _scenario(tmp_path), tmp_path / "out"

    def child_setup():
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # as a terminal gives it (a background test ignores it)
        os.setpgrp()

    process = subprocess.Popen([sys.executable, "-m", "adonis_drake.app.cli", "optimize", str(path), "--budget", "40",
                                "--workers", "2", "--out", str(out)], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True, preexec_fn=child_setup)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:  # until a trial has finished: the workers are up and busy
        time.sleep(1.0)
        try:
            trials = optuna.load_study(study_name="search", storage=f"sqlite:///{out / 'study.db'}").trials
        except Exception:  # not created yet
            continue
        if any(t.state.name == "COMPLETE" for t in trials):
            break
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130 and "Traceback" not in err, err
    last = err.rstrip().splitlines()[-1]
    assert re.fullmatch(rf"adonis-drake: interrupted by Ctrl-C \(SIGINT\) after \d+ of 40 trials; "
                        rf"{re.escape(str(out / 'study.db'))} keeps them: the same command with --resume continues",
                        last), last
    assert "FutureWarning" not in err, err


def dying_trial(scenario_yaml: str, values: dict) -> dict:
    """A stand-in trial: its worker process dies when reach_time_s > 1.5, else a cost at once."""
    if values["controller.reach_time_s"] > 1.5:
        os._exit(1)
    cost = abs(values["controller.reach_time_s"] - 1.2)
    return {"cost": cost, "objective": cost, "duration_s": 1.0, "goals_missed": 0, "min_clearance_m": 0.01,
            "joint_limits_passed": 0}


def test_a_worker_that_dies_fails_its_trial_and_the_search_goes_on(tmp_path):
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module
    result = optimize(_scenario(tmp_path), budget=10, out=tmp_path / "out", workers=2, seed=0, progress=False,
                      trial_function=dying_trial)
    states = result.trials.set_index("trial")["state"]
    reach = result.trials.set_index("trial")["param_controller.reach_time_s"]
    assert len(states) == 10 and (states[reach > 1.5] == "FAIL").all() and (states[reach <= 1.5] == "COMPLETE").all()
    assert (reach > 1.5).any() and (reach <= 1.5).sum() >= 2


@pytest.mark.parametrize("edit,budget,field,expect", [
    (("controller.reach_time_s", "controller.reach_speed"), 4, "search.parameters[0].name", "unknown parameter"),
    (("low: 0.5, high: 2.0", "low: 2.0, high: 0.5"), 4, "search.parameters[0].low", "low < high"),
    (("low: 0.05, high: 0.4", "low: -0.2, high: 0.4"), 4, "search.parameters[1].low", "outside what the controller"),
    (("sampler: tpe", "sampler: annealing"), 4, "search.sampler", "unknown sampler"),
    (("sampler: tpe", "sampler: tpe"), 0, "--budget", "a whole number of trials >= 1"),
    # The first trial is the scenario's own setting (reach_time_s 1.0 by default).
    (("low: 0.5, high: 2.0", "low: 1.5, high: 2.0"), 4, "search.parameters[0].low",
     r"the search starts at the scenario's own controller.reach_time_s \(1\), outside \[1.5, 2\]: widen the "
     r"bounds or set controller.reach_time_s inside them"),
])
def test_a_bad_search_is_refused_naming_the_field_before_any_trial(tmp_path, edit, budget, field, expect):
    path = _scenario(tmp_path, SEARCH.replace(*edit))
    with pytest.raises(TaskError, match=expect) as info:
        optimize(path, budget=budget, out=tmp_path / "out", progress=False)
    assert info.value.field.startswith(field) and not (tmp_path / "out").exists()


def test_an_unreachable_scheduler_is_a_clear_error_within_ten_seconds(tmp_path):
    start = time.monotonic()
    with pytest.raises(SearchError, match="could not reach a Dask scheduler"):
        optimize(_scenario(tmp_path), budget=2, out=tmp_path / "out", scheduler="tcp://127.0.0.1:9", progress=False)
    assert time.monotonic() - start < 15.0
    assert not (tmp_path / "out" / "study.db").exists()  # so the same command, run again, is not told to --resume


def test_a_resume_with_another_scenario_is_refused_naming_both(tmp_path):
    """A study keeps the hash of the inputs its trials ran; resuming it with an edited scenario would
    mix two studies' costs."""
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    path, out = _scenario(tmp_path), tmp_path / "out"
    optimize(path, budget=2, out=out, seed=0, progress=False, trial_function=dying_trial)
    path.write_text(SEARCH.replace("via_tolerance_m: 0.06", "via_tolerance_m: 0.07"))
    with pytest.raises(SearchError, match=r"the search stored here ran .*search.yaml \(inputs SHA-256 [0-9a-f]{12}"
                                          r"\.\.\.\); .*search.yaml .* now hashes to [0-9a-f]{12}"):
        optimize(path, budget=4, out=out, seed=0, resume=True, progress=False, trial_function=dying_trial)
    path.write_text(SEARCH)  # the original again: it resumes
    assert len(optimize(path, budget=3, out=out, seed=0, resume=True, progress=False,
                        trial_function=dying_trial).trials) == 3


def test_human_timing_takes_each_subtasks_duration_from_the_papers_human_column(tmp_path):
    """The scenario's timing: human gives subtasks 1-12 the paper's human times (read here from the
    data file), keeps 13-14's own; a CSV must have subtask and duration_s > 0."""
    from adonis_drake.sim.scenario import TimingConfig, retimed
    from adonis_drake.tasks import load_task

    task = load_task(REPO_ROOT / "tasks" / "macarena_ik.yaml")
    human = pd.read_csv(REPO_ROOT / "data" / "figure3_jerk.csv").set_index("subtask")["human_time_s"]
    timed = retimed(task, TimingConfig(source="human", scale=2.0))
    for s, original in zip(timed.subtasks, task.subtasks, strict=True):
        want = 2.0 * human[s.id] if s.id in human.index else (original.duration_s if s.oscillation else
                                                               2.0 * original.duration_s)
        assert s.duration_s == pytest.approx(want), s.id
    bad = tmp_path / "times.csv"
    bad.write_text("subtask,duration_s\n5,-1\n")
    with pytest.raises(TaskError, match="durations > 0 s") as info:
        retimed(task, TimingConfig(source=str(bad)))
    assert info.value.field.startswith("timing.source")
    with pytest.raises(TaskError, match="a subtask id of the dance") as info:
        retimed(task, TimingConfig(durations_s={"99": 1.0}))
    assert info.value.field.startswith("timing.durations_s.99")


def quick_trial(scenario_yaml: str, values: dict) -> dict:
    """A stand-in trial with two conflicting objectives: cost falls as the reach time grows, the
    duration rises with it."""
    reach = values["controller.reach_time_s"]
    return {"cost": 1.0 / reach, "objective": 1.0 / reach, "duration_s": 10.0 * reach, "goals_missed": 0,
            "min_clearance_m": 0.01, "joint_limits_passed": 0}


def test_two_objectives_give_a_pareto_plot_and_one_worker_with_a_seed_is_reproducible(tmp_path):
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    text = SEARCH.replace("sampler: tpe", "sampler: nsga2\n  duration_objective: true")
    runs = [optimize(_scenario(tmp_path, text), budget=6, out=tmp_path / f"out{k}", workers=1, seed=5, progress=False,
                     trial_function=quick_trial) for k in range(2)]
    assert (tmp_path / "out0" / "pareto.png").is_file()
    columns = ["param_controller.reach_time_s", "param_controller.bell_floor", "cost"]
    pd.testing.assert_frame_equal(runs[0].trials[columns], runs[1].trials[columns])
