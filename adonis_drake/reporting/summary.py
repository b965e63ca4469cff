"""The text summaries a run and a reproduction print and keep (summary.txt)."""

import pandas as pd

from adonis_drake.evaluation.body import warning_lines
from adonis_drake.reporting.figure3 import Claim


def format_summary(controller: str, log, table: pd.DataFrame) -> str:
    """A few lines: speed, reached count, clearance, the per-subtask table, and a warning line per
    body problem (two parts through each other, a joint driven into its limit)."""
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
        *warning_lines(table),
    ]
    return "\n".join(lines) + "\n"


def format_reproduction(figure3: pd.DataFrame, claims: list[Claim], runs: dict, wall: float) -> str:
    """The terminal summary: speeds, the jerk table, the claims."""
    lines = []
    for name, r in runs.items():
        lines.append(f"{name}: {r.log.time_s[-1]:.2f} s simulated, real-time factor {r.log.real_time_factor:.1f}")
        lines += [f"{name}: {line}" for line in warning_lines(r.subtasks)]
    cols = ["subtask", "torque_jerk", "ours_torque_jerk", "ours_torque_time_s", "force_jerk", "ours_force_jerk",
            "ours_force_time_s"]
    cols += [c for name in ("force_orientation", "torque_human", "torque_optimised", "force_optimised")
             for c in (f"ours_{name}_jerk", f"ours_{name}_time_s") if c in figure3.columns]
    lines.append(figure3[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    for c in claims:
        lines.append(f"[{'PASS' if c.passed else 'FAIL'}] {c.text} {c.detail}")
    lines.append(f"reproduction took {wall:.1f} s wall")
    return "\n".join(lines) + "\n"


def format_ending(tables: dict[str, pd.DataFrame]) -> str:
    """ending.md: per run, the subtasks with a second hand or an oscillation (the Macarena's 13-14)
    and their maintenance and co-activation goals."""
    lines = ["# The ending: maintenance and co-activation goals", "",
             "Hip circles (an oscillation co-active with two held reaches) and the clap (two reaches together). "
             "Frequency by FFT of the logged joint, amplitude over the full-amplitude cycles (achieved / requested, "
             "the joint farthest from its request), squared jerk per cycle of the joint (rad^2/s^5); palm gap: "
             "the palm centres' distance at the end; arrival gap: between the two palms' arrivals (1 cm of their "
             "end). Kept: frequency within 5% and amplitude within 20%.", "",
             "| run | subtask | reached | duration s | frequency Hz (requested) | amplitude ratio | jerk per cycle "
             "| palm gap cm | arrival gap s | min clearance cm |",
             "|---|---|---|---|---|---|---|---|---|---|"]

    def cell(value, fmt):
        return "" if pd.isna(value) else format(value, fmt)
    for run, table in tables.items():
        for r in table.itertuples():
            if pd.isna(r.other_hand) and pd.isna(r.oscillation_frequency_hz):
                continue
            frequency = ("" if pd.isna(r.oscillation_frequency_hz) else
                         f"{r.oscillation_frequency_hz:.3f} ({r.oscillation_requested_hz:g})")
            lines.append(f"| {run} | {r.subtask} | {r.goal_status} | {cell(r.duration_s, '.2f')} | {frequency} | "
                         f"{cell(r.oscillation_amplitude_ratio, '.3f')} | "
                         f"{cell(r.oscillation_jerk_per_cycle, '.3g')} | "
                         f"{cell(r.palm_gap_m * 100, '.1f')} | {cell(r.arrival_gap_s, '.3f')} | "
                         f"{cell(r.min_clearance_m * 100, '.2f')} |")
    return "\n".join(lines) + "\n"
