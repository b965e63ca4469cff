"""The main job: every registered controller dances the Macarena (its default scenario and its
variants, e.g. the force field in orientation mode); Figure 3 is recomputed beside the paper's.

Writes one folder (default results/latest/) with a run folder per standard run, figure3.csv/.md,
claims.md, the plots, a filmstrip of each run's end poses and the Meshcat playbacks.
"""

import dataclasses
import os
import pathlib
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from adonis_drake.app.files import provenance, write_csv_atomic, write_text_atomic
from adonis_drake.app.run_folder import StagedRunFolder, early_end_status, update_manifest
from adonis_drake.app.runs import RunResult, run_into_folder
from adonis_drake.controllers.registry import CONTROLLERS
from adonis_drake.model import JOINT_NAMES, LANDMARK_NAMES, make_adonis_diagram
from adonis_drake.reporting.figure3 import Claim, figure3_report
from adonis_drake.reporting.filmstrip import PoseRenderer, write_filmstrip
from adonis_drake.reporting.plots import plot_jerk, plot_joint_angles, plot_palm_paths, plot_speed_profiles
from adonis_drake.reporting.summary import format_ending, format_reproduction
from adonis_drake.sim.scenario import SCENARIO_DIR, load_scenario, run_stem, standard_runs, validate_scenario
from adonis_drake.tasks import TaskError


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
              progress: bool | None = None) -> Reproduction:
    """Runs every standard scenario (scenarios/macarena_<controller>[_<variant>].yaml) and writes
    the reproduction folder, as one transaction (see `run_folder`): every scenario is validated
    first, and the folder appears only when all of it is written."""
    start = time.perf_counter()
    standard = standard_runs()
    scenarios = {label: load_scenario(path) for label, (_, path) in standard.items()}
    dances = {scenario.dance_path for scenario in scenarios.values()}
    if len(dances) != 1:  # Figure 3 compares the controllers on one dance
        raise TaskError(SCENARIO_DIR, "dance_path", f"the standard scenarios name different dances: {sorted(dances)}")
    tasks = {label: validate_scenario(scenario, standard[label][1]) for label, scenario in scenarios.items()}
    with StagedRunFolder(out, force=force) as staging:
        update_manifest(staging.path, **provenance(), controllers=list(CONTROLLERS), runs=list(standard))
        runs = {}
        for label, (_, path) in standard.items():
            scenario = scenarios[label]
            scenario = dataclasses.replace(scenario, output=dataclasses.replace(scenario.output, playback=playback))
            run_folder = staging.path / run_stem(label)
            run_folder.mkdir()
            update_manifest(run_folder, status="running")
            try:
                runs[label] = run_into_folder(scenario, tasks[label], run_folder, scenario_path=path,
                                              progress=progress)
            except BaseException as e:
                status, message = early_end_status(e)
                update_manifest(run_folder, status=status, message=message, **getattr(e, "manifest_fields", {}))
                raise
            update_manifest(run_folder, status="complete")
            html = run_folder / f"playback_{scenario.entry.stem}.html"
            if html.exists():
                os.replace(html, staging.path / f"playback_{run_stem(label)}.html")
        task = tasks["joint-torque"]
        figure3, claims, texts = figure3_report({run_stem(label): r.evaluation for label, r in runs.items()})
        write_csv_atomic(staging.path / "figure3.csv", figure3)
        for file_name, text in texts.items():
            write_text_atomic(staging.path / file_name, text)
        plot_jerk(figure3, staging.path / "jerk_per_subtask.png")
        logs = {name: r.frame for name, r in runs.items()}
        plot_palm_paths(logs, landmark_positions_W(), staging.path / "palm_paths.png")
        plot_speed_profiles(logs, {s.id: s.hand for s in task.subtasks}, staging.path / "speed_profiles.png")
        plot_joint_angles(runs["joint-torque"].frame, JOINT_NAMES, staging.path / "joint_angles_joint_torque.png")
        renderer = PoseRenderer()
        for label, r in runs.items():
            title = f"{label}: the end pose of every subtask it performs (and the middle of 7, 8, 13)"
            write_filmstrip(r.frame, task, staging.path / f"filmstrip_{run_stem(label)}.png", title, renderer)
        ending = format_ending({label: r.subtasks for label, r in runs.items()})
        write_text_atomic(staging.path / "ending.md", ending)
        wall = time.perf_counter() - start
        write_text_atomic(staging.path / "summary.txt", format_reproduction(figure3, claims, runs, wall) + ending)
    out = staging.target
    runs = {label: dataclasses.replace(r, out=out / run_stem(label)) for label, r in runs.items()}
    return Reproduction(out=out, runs=runs, figure3=figure3, claims=claims, wall_s=wall)
