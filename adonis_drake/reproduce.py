"""The main job: both controllers dance the Macarena; Figure 3 is recomputed beside the paper's.

Writes one folder (default results/latest/) with the per-controller run folders, figure3.csv/.md,
claims.md, the plots and both Meshcat playbacks.
"""

import os
import pathlib
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from adonis_drake.io import write_csv_atomic, write_text_atomic
from adonis_drake.model import JOINT_NAMES, LANDMARK_NAMES, make_adonis_diagram
from adonis_drake.plots import plot_jerk, plot_joint_angles, plot_palm_paths, plot_speed_profiles
from adonis_drake.report import Claim, write_report
from adonis_drake.runs import RunResult, evaluation_table, prepare_run_folder, run_macarena
from adonis_drake.tasks import DEFAULT_TASK_PATH, load_task

RUN_DIRS = {"joint-torque": "joint_torque", "force-field": "force_field"}


@dataclass
class Reproduction:
    """What `reproduce` made."""

    out: pathlib.Path
    runs: dict[str, RunResult]
    evaluations: dict[str, pd.DataFrame]
    figure3: pd.DataFrame
    claims: list[Claim]
    wall_s: float


def landmark_positions_W() -> dict[str, np.ndarray]:
    """World positions of the body landmarks at the neutral posture, for the plots."""
    diagram, adonis = make_adonis_diagram()
    context = adonis.plant.CreateDefaultContext()
    return {name: adonis.landmark_frame(name).CalcPoseInWorld(context).translation() for name in LANDMARK_NAMES}


def reproduce(out: pathlib.Path | str = "results/latest", *, force: bool = False, playback: bool = True,
              task_path: pathlib.Path | str = DEFAULT_TASK_PATH, progress: bool | None = None) -> Reproduction:
    """Runs both controllers and writes the reproduction folder."""
    start = time.perf_counter()
    out = prepare_run_folder(pathlib.Path(out), force)
    task = load_task(task_path)
    runs, evaluations = {}, {}
    for controller, folder in RUN_DIRS.items():
        result = run_macarena(controller, task_path=task_path, out=out / folder, force=True, playback=playback,
                              progress=progress)
        runs[controller] = result
        evaluations[folder] = evaluation_table(result, task)
        write_csv_atomic(out / folder / "evaluation.csv", evaluations[folder])
        html = out / folder / f"playback_{folder}.html"
        if playback and html.exists():
            os.replace(html, out / html.name)
    figure3, claims = write_report(out, evaluations)
    plot_jerk(figure3, out / "jerk_per_subtask.png")
    logs = {name: r.frame for name, r in runs.items()}
    plot_palm_paths(logs, landmark_positions_W(), out / "palm_paths.png")
    plot_speed_profiles(logs, {s.id: s.hand for s in task.subtasks}, out / "speed_profiles.png")
    plot_joint_angles(runs["joint-torque"].frame, JOINT_NAMES, out / "joint_angles_joint_torque.png")
    wall = time.perf_counter() - start
    write_text_atomic(out / "summary.txt", format_reproduction(figure3, claims, runs, wall))
    return Reproduction(out=out, runs=runs, evaluations=evaluations, figure3=figure3, claims=claims, wall_s=wall)


def format_reproduction(figure3: pd.DataFrame, claims: list[Claim], runs: dict[str, RunResult], wall: float) -> str:
    """The terminal summary: speeds, the jerk table, the claims."""
    lines = []
    for name, r in runs.items():
        lines.append(f"{name}: {r.log.time_s[-1]:.2f} s simulated, real-time factor {r.log.real_time_factor:.1f}")
    cols = ["subtask", "torque_jerk", "ours_torque_jerk", "ours_torque_time_s", "force_jerk", "ours_force_jerk",
            "ours_force_time_s"]
    lines.append(figure3[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    for c in claims:
        lines.append(f"[{'PASS' if c.passed else 'FAIL'}] {c.text} {c.detail}")
    lines.append(f"reproduction took {wall:.1f} s wall")
    return "\n".join(lines) + "\n"
