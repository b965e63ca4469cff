"""The text summaries a run and a reproduction print and keep (summary.txt)."""

import pandas as pd

from adonis_drake.reporting.figure3 import Claim


def format_summary(controller: str, log, table: pd.DataFrame) -> str:
    """A few lines: speed, reached count, clearance, and the per-subtask table."""
    applicable = table[table["applicable"]]
    reached = int(applicable["reached"].sum())
    closest = applicable.loc[applicable["min_clearance_m"].idxmin()]
    position_only = int((applicable["goal_status"] == "position reached, palm not controlled").sum())
    palm_note = f"; {position_only} of them by position only, the palm not controlled" if position_only else ""
    lines = [
        f"{controller}: {log.time_s[-1]:.2f} s simulated in {log.wall_time_s:.2f} s wall "
        f"(real-time factor {log.real_time_factor:.1f})",
        f"subtasks reached: {reached}/{len(applicable)} applicable ({len(table) - len(applicable)} not applicable"
        f"{palm_note}); "
        f"minimum clearance between any two bodies not joined by a joint {closest['min_clearance_m'] * 100:.2f} cm "
        f"({closest['closest_pair']}, subtask {closest['subtask']})",
        table.to_string(index=False, float_format=lambda x: f"{x:.4g}"),
    ]
    return "\n".join(lines) + "\n"


def format_reproduction(figure3: pd.DataFrame, claims: list[Claim], runs: dict, wall: float) -> str:
    """The terminal summary: speeds, the jerk table, the claims."""
    lines = []
    for name, r in runs.items():
        lines.append(f"{name}: {r.log.time_s[-1]:.2f} s simulated, real-time factor {r.log.real_time_factor:.1f}")
    cols = ["subtask", "torque_jerk", "ours_torque_jerk", "ours_torque_time_s", "force_jerk", "ours_force_jerk",
            "ours_force_time_s"]
    cols += [c for c in ("ours_force_orientation_jerk", "ours_force_orientation_time_s") if c in figure3.columns]
    lines.append(figure3[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    for c in claims:
        lines.append(f"[{'PASS' if c.passed else 'FAIL'}] {c.text} {c.detail}")
    lines.append(f"reproduction took {wall:.1f} s wall")
    return "\n".join(lines) + "\n"
