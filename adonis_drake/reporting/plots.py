"""PNG plots of a reproduction: jerk per subtask, palm paths, speed profiles, joint angles."""

import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from adonis_drake.evaluation.metrics import min_jerk_speed_shape, palm_path, subtask_windows  # noqa: E402

# The whole-dance plots draw every 5th logged row (5 ms at the plant's 1 ms): at their size the
# curves are the same, and drawing 80 k-point lines twice (layout, then the file) took seconds.
WHOLE_DANCE_EVERY = 5


def plot_jerk(table: pd.DataFrame, path: pathlib.Path) -> None:
    """Squared jerk per subtask on a log scale: the paper's three columns and ours, grouped."""
    columns = [("human_jerk", "paper: human", "#999999"), ("torque_jerk", "paper: torque-driven", "#f4a582"),
               ("force_jerk", "paper: force-driven", "#92c5de"), ("ours_torque_jerk", "ours: joint torque", "#ca0020"),
               ("ours_force_jerk", "ours: force field", "#0571b0"),
               ("ours_force_orientation_jerk", "ours: force field + orientation", "#4dac26"),
               ("ours_torque_human_jerk", "ours: joint torque, human timing", "#e66101"),
               ("ours_torque_optimised_jerk", "ours: joint torque, optimised", "#7b3294"),
               ("ours_force_optimised_jerk", "ours: force field, optimised", "#008837")]
    columns = [c for c in columns if c[0] in table.columns]
    x = np.arange(len(table))
    width = 0.8 / len(columns)
    fig, ax = plt.subplots(figsize=(11, 4.5))
    for i, (col, label, colour) in enumerate(columns):
        ax.bar(x + (i - (len(columns) - 1) / 2) * width, table[col].to_numpy(dtype=float), width, label=label,
               color=colour)
    ax.set_yscale("log")
    ax.set_xticks(x, [str(s) for s in table.subtask])
    ax.set_xlabel("subtask")
    ax.set_ylabel("squared jerk (paper: printed m²/s⁶; ours: m²/s⁵)")
    ax.set_title("Figure 3 reproduced: squared hand jerk per subtask (missing bar: not performed)")
    ax.legend(ncol=3, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_palm_paths(logs: dict[str, pd.DataFrame], landmarks_W: dict[str, np.ndarray], path: pathlib.Path) -> None:
    """Both palms' paths in front (y-z) and side (x-z) views for each controller, landmarks marked."""
    fig, axes = plt.subplots(len(logs), 2, figsize=(10, 5 * len(logs)), squeeze=False)
    for row, (name, log) in enumerate(logs.items()):
        for col, (i, j, view) in enumerate(((1, 2, "front view (y, z)"), (0, 2, "side view (x, z)"))):
            ax = axes[row, col]
            for hand, colour in (("right", "#ca0020"), ("left", "#0571b0")):
                p = log[[f"{hand}_palm_{a}" for a in "xyz"]].to_numpy()[::WHOLE_DANCE_EVERY]
                ax.plot(p[:, i], p[:, j], color=colour, lw=0.8, label=f"{hand} palm")
            for label, p in landmarks_W.items():
                ax.plot(p[i], p[j], "k^", ms=5)
                ax.annotate(label, (p[i], p[j]), fontsize=6)
            ax.set_aspect("equal")
            ax.set_title(f"{name}: {view}")
            ax.set_xlabel("y (m, left +)" if i == 1 else "x (m, forward +)")
            ax.set_ylabel("z (m)")
            ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_speed_profiles(logs: dict[str, pd.DataFrame], hands: dict[int, str], path: pathlib.Path) -> None:
    """Per subtask, the moving palm's speed against normalised time, over the minimum-jerk bell."""
    ids = sorted(hands)
    fig, axes = plt.subplots(3, 4, figsize=(13, 8), squeeze=False)
    for ax, k in zip(axes.flat, ids, strict=False):
        for (name, log), colour in zip(logs.items(), ("#ca0020", "#0571b0", "#4dac26"), strict=False):
            windows = subtask_windows(log)
            if k not in windows:
                continue
            t, p, v = palm_path(log, hands[k], *windows[k])
            speed = np.linalg.norm(v, axis=1) if v is not None else np.linalg.norm(np.gradient(p, t, axis=0), axis=1)
            if speed.max() > 0:
                ax.plot((t - t[0]) / (t[-1] - t[0]), speed / speed.max(), color=colour, lw=1, label=name)
        tau = np.linspace(0, 1, 101)
        ax.plot(tau, min_jerk_speed_shape(101) / 1.875, "k--", lw=0.8, label="minimum jerk")
        ax.set_title(f"subtask {k}", fontsize=9)
        ax.set_xlabel("t / T", fontsize=8)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle("Normalised palm speed per subtask against the minimum-jerk bell")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_joint_angles(log: pd.DataFrame, joint_names, path: pathlib.Path) -> None:
    """Joint angles over time (degrees), trunk and each arm in its own panel, subtasks shaded."""
    groups = [("trunk", [n for n in joint_names if n.startswith(("waist", "neck"))]),
              ("right arm", [n for n in joint_names if n.startswith("right")]),
              ("left arm", [n for n in joint_names if n.startswith("left")])]
    fig, axes = plt.subplots(3, 1, figsize=(11, 9), sharex=True)
    t = log["time_s"].to_numpy()
    every = slice(None, None, WHOLE_DANCE_EVERY)
    for ax, (title, names) in zip(axes, groups, strict=True):
        for n in names:
            ax.plot(t[every], np.degrees(log[f"q_{n}"].to_numpy()[every]), lw=0.9, label=n)
        for k, (i0, i1) in subtask_windows(log).items():
            if k % 2:
                ax.axvspan(t[i0], t[i1], color="0.93")
        ax.set_ylabel("deg")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=6, ncol=4)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
