"""The main job: every registered controller dances the Macarena; Figure 3 is recomputed beside the paper's.

Writes one folder (default results/latest/) with a run folder per controller, figure3.csv/.md,
claims.md, the plots and the Meshcat playbacks.
"""

import dataclasses
import os
import pathlib
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from adonis_drake.app.files import write_csv_atomic, write_text_atomic
from adonis_drake.app.runs import RunResult, prepare_run_folder, run_scenario
from adonis_drake.controllers.registry import CONTROLLERS
from adonis_drake.model import JOINT_NAMES, LANDMARK_NAMES, make_adonis_diagram
from adonis_drake.reporting.figure3 import Claim, figure3_report
from adonis_drake.reporting.plots import plot_jerk, plot_joint_angles, plot_palm_paths, plot_speed_profiles
from adonis_drake.reporting.summary import format_reproduction
from adonis_drake.sim.scenario import default_scenario_path, load_scenario
from adonis_drake.tasks import load_task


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
    the reproduction folder."""
    start = time.perf_counter()
    out = prepare_run_folder(pathlib.Path(out), force)
    runs, dances = {}, set()
    for name, entry in CONTROLLERS.items():
        path = default_scenario_path(name)
        scenario = load_scenario(path)
        scenario = dataclasses.replace(scenario, output=dataclasses.replace(scenario.output, playback=playback))
        runs[name] = run_scenario(scenario, scenario_path=path, out=out / entry.stem, force=True, progress=progress)
        dances.add(scenario.dance_path)
        html = out / entry.stem / f"playback_{entry.stem}.html"
        if html.exists():
            os.replace(html, out / html.name)
    if len(dances) != 1:  # Figure 3 compares the controllers on one dance
        raise ValueError(f"the standard scenarios name different dances: {sorted(dances)}")
    task = load_task(dances.pop())
    figure3, claims, texts = figure3_report({CONTROLLERS[n].stem: r.evaluation for n, r in runs.items()})
    write_csv_atomic(out / "figure3.csv", figure3)
    for file_name, text in texts.items():
        write_text_atomic(out / file_name, text)
    plot_jerk(figure3, out / "jerk_per_subtask.png")
    logs = {name: r.frame for name, r in runs.items()}
    plot_palm_paths(logs, landmark_positions_W(), out / "palm_paths.png")
    plot_speed_profiles(logs, {s.id: s.hand for s in task.subtasks}, out / "speed_profiles.png")
    plot_joint_angles(runs["joint-torque"].frame, JOINT_NAMES, out / "joint_angles_joint_torque.png")
    wall = time.perf_counter() - start
    write_text_atomic(out / "summary.txt", format_reproduction(figure3, claims, runs, wall))
    return Reproduction(out=out, runs=runs, figure3=figure3, claims=claims, wall_s=wall)
