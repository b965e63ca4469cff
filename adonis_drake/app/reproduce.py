"""The main job: every registered controller dances the Macarena; Figure 3 is recomputed beside the paper's.

Writes one folder (default results/latest/) with a run folder per controller, figure3.csv/.md,
claims.md, the plots, a filmstrip of each controller's end poses and the Meshcat playbacks.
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
from adonis_drake.reporting.summary import format_reproduction
from adonis_drake.sim.scenario import SCENARIO_DIR, default_scenario_path, load_scenario, validate_scenario
from adonis_drake.tasks import TaskError


@dataclass
class Reproduction:
    """What `reproduce` made."""

    out: pathlib.Path
    runs: dict[str, RunResult]  # by controller name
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
    """Runs each controller's default scenario (scenarios/macarena_<controller>.yaml) and writes
    the reproduction folder, as one transaction (see `run_folder`): every scenario is validated
    first, and the folder appears only when all of it is written."""
    start = time.perf_counter()
    scenarios = {name: load_scenario(default_scenario_path(name)) for name in CONTROLLERS}
    dances = {scenario.dance_path for scenario in scenarios.values()}
    if len(dances) != 1:  # Figure 3 compares the controllers on one dance
        raise TaskError(SCENARIO_DIR, "dance_path", f"the standard scenarios name different dances: {sorted(dances)}")
    tasks = {name: validate_scenario(scenario, default_scenario_path(name)) for name, scenario in scenarios.items()}
    with StagedRunFolder(out, force=force) as staging:
        update_manifest(staging.path, **provenance(), controllers=list(CONTROLLERS))
        runs = {}
        for name, entry in CONTROLLERS.items():
            scenario = scenarios[name]
            scenario = dataclasses.replace(scenario, output=dataclasses.replace(scenario.output, playback=playback))
            run_folder = staging.path / entry.stem
            run_folder.mkdir()
            update_manifest(run_folder, status="running")
            try:
                runs[name] = run_into_folder(scenario, tasks[name], run_folder,
                                             scenario_path=default_scenario_path(name), progress=progress)
            except BaseException as e:
                status, message = early_end_status(e)
                update_manifest(run_folder, status=status, message=message, **getattr(e, "manifest_fields", {}))
                raise
            update_manifest(run_folder, status="complete")
            html = run_folder / f"playback_{entry.stem}.html"
            if html.exists():
                os.replace(html, staging.path / html.name)
        task = tasks["joint-torque"]
        figure3, claims, texts = figure3_report({CONTROLLERS[n].stem: r.evaluation for n, r in runs.items()})
        write_csv_atomic(staging.path / "figure3.csv", figure3)
        for file_name, text in texts.items():
            write_text_atomic(staging.path / file_name, text)
        plot_jerk(figure3, staging.path / "jerk_per_subtask.png")
        logs = {name: r.frame for name, r in runs.items()}
        plot_palm_paths(logs, landmark_positions_W(), staging.path / "palm_paths.png")
        plot_speed_profiles(logs, {s.id: s.hand for s in task.subtasks}, staging.path / "speed_profiles.png")
        plot_joint_angles(runs["joint-torque"].frame, JOINT_NAMES, staging.path / "joint_angles_joint_torque.png")
        renderer = PoseRenderer()
        for name, r in runs.items():
            write_filmstrip(r.frame, task, staging.path / f"filmstrip_{CONTROLLERS[name].stem}.png",
                            f"{name}: the end pose of every subtask it performs (and the middle of 7 and 8)", renderer)
        wall = time.perf_counter() - start
        write_text_atomic(staging.path / "summary.txt", format_reproduction(figure3, claims, runs, wall))
    out = staging.target
    runs = {name: dataclasses.replace(r, out=out / CONTROLLERS[name].stem) for name, r in runs.items()}
    return Reproduction(out=out, runs=runs, figure3=figure3, claims=claims, wall_s=wall)
