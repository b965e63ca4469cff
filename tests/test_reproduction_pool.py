"""The reproduction's runs on a pool of processes: results in the standard order, a failed run's error
across the process boundary with its message (ours: exit 2; a bug: its traceback), and the runs it
stopped marked in their manifests. No dance is simulated: `run_standard` is replaced by stand-ins
(the pool's workers are forked, so they see the replacement)."""

import pathlib
import time

import pytest

from adonis_drake.app import reproduce as reproduce_module
from adonis_drake.app.reproduce import StandardRun, mark_unfinished, run_standard_runs
from adonis_drake.app.run_folder import read_manifest, update_manifest
from adonis_drake.errors import AdonisError
from adonis_drake.sim.scenario import run_stem
from adonis_drake.tasks import TaskError


def _jobs(staging: pathlib.Path, labels) -> list[StandardRun]:
    jobs = []
    for label in labels:
        job = StandardRun(label, scenario=None, task=None, scenario_path=pathlib.Path(f"{label}.yaml"),
                          staging=staging, progress=False)
        job.folder.mkdir(parents=True)
        update_manifest(job.folder, status="running")
        jobs.append(job)
    return jobs


def _stand_in(job: StandardRun, renderer=None) -> str:
    if job.label == "slow":
        time.sleep(0.3)  # finishes after the fast one: the results must still come in the jobs' order
    if job.label == "ours":
        raise TaskError("dance.yaml", "subtasks[2].duration_s", "expected a number")
    if job.label == "bug":
        raise ZeroDivisionError("a bug in a worker")
    return f"result of {job.label}"


@pytest.mark.parametrize("processes", [1, 2])
def test_results_come_in_the_jobs_order(tmp_path, monkeypatch, processes):
    monkeypatch.setattr(reproduce_module, "run_standard", _stand_in)
    jobs = _jobs(tmp_path, ["slow", "fast", "third"])
    assert run_standard_runs(jobs, processes) == ["result of slow", "result of fast", "result of third"]


def test_our_error_in_a_worker_arrives_with_its_message(tmp_path, monkeypatch):
    monkeypatch.setattr(reproduce_module, "run_standard", _stand_in)
    with pytest.raises(AdonisError) as caught:
        run_standard_runs(_jobs(tmp_path, ["fast", "ours"]), 2)
    assert str(caught.value) == "dance.yaml: subtasks[2].duration_s: expected a number"


def test_a_bug_in_a_worker_keeps_its_traceback(tmp_path, monkeypatch):
    monkeypatch.setattr(reproduce_module, "run_standard", _stand_in)
    with pytest.raises(RuntimeError) as caught:
        run_standard_runs(_jobs(tmp_path, ["bug", "fast"]), 2)
    assert not isinstance(caught.value, AdonisError)
    message = str(caught.value)
    assert message.startswith("bug, in its worker process:") and "ZeroDivisionError: a bug in a worker" in message
    assert "Traceback" in message and "_stand_in" in message


def test_runs_still_going_when_the_reproduction_stops_are_marked(tmp_path):
    jobs = _jobs(tmp_path, ["done", "stopped"])
    update_manifest(jobs[0].folder, status="complete")
    mark_unfinished(tmp_path, ["done", "stopped", "never-made"], KeyboardInterrupt())
    assert read_manifest(tmp_path / run_stem("done"))["status"] == "complete"
    stopped = read_manifest(tmp_path / run_stem("stopped"))
    assert stopped["status"] == "interrupted"
    assert stopped["message"] == ("the reproduction stopped before this run ended: "
                                  "interrupted by Ctrl-C (SIGINT)")


def _write(path, text):
    path.write_text(text)


def _broken(path, text):
    raise ValueError("a bug in a plot")


@pytest.mark.parametrize("parallel", [False, True])
def test_figures_are_drawn_each_in_its_process_and_a_failed_one_is_named(tmp_path, parallel):
    from adonis_drake.app.reproduce import draw_figures

    draw_figures([(_write, (tmp_path / "a.png", "a")), (_write, (tmp_path / "b.png", "b"))], parallel=parallel)
    assert (tmp_path / "a.png").read_text() == "a" and (tmp_path / "b.png").read_text() == "b"
    with pytest.raises(RuntimeError if parallel else ValueError, match="_broken" if parallel else "a bug"):
        draw_figures([(_write, (tmp_path / "c.png", "c")), (_broken, (tmp_path / "d.png", "d"))], parallel=parallel)
