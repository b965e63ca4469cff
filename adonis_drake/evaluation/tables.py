"""The per-subtask tables of a run: subtasks.csv (goals, clearance, jerk) and evaluation.csv."""

import dataclasses
from collections.abc import Callable

import numpy as np
import pandas as pd

from adonis_drake.evaluation.body import body_status, collision, limit_hits
from adonis_drake.evaluation.contact import (
    AskedTouch,
    deepest_penetration_m,
    logged_pairs,
    read_touch,
    strongest_other_contact,
)
from adonis_drake.evaluation.goals import PALM_NORMAL_TOLERANCE_DEG, check_goal
from adonis_drake.evaluation.metrics import EVALUATION_COLUMNS, bell_correlation, subtask_windows
from adonis_drake.evaluation.run_log import RunLog
from adonis_drake.evaluation.together import ARRIVAL_GAP_S, arrival_gap_s, oscillation_result
from adonis_drake.model import JOINT_NAMES, Adonis
from adonis_drake.planning.targets import gaze_error_deg, palm_normal_error_deg
from adonis_drake.tasks import Task

# Force-field acceptance: the palm ends within 3 cm of the subtask's final EP.
FORCE_FIELD_TOLERANCE_M = 0.03
# Columns of the subtasks with a second hand or an oscillation (NaN elsewhere; evaluation.together).
TOGETHER_COLUMNS = ("other_hand", "other_reached", "other_goal_error", "other_palm_normal_error_deg", "arrival_gap_s",
                    "palm_gap_m",
                    "oscillation_frequency_hz", "oscillation_requested_hz", "oscillation_amplitude_ratio",
                    "oscillation_jerk_per_cycle", "oscillation_kept", "oscillation_note")
# Columns of a run with self-contact (module `evaluation.contact`).
CONTACT_COLUMNS = ("max_penetration_m", "unasked_contact_N", "unasked_contact_pair")


def contact_row(frame: pd.DataFrame, rows: tuple[int, int], asked: list[str]) -> dict:
    """The CONTACT_COLUMNS of a step over the log's rows [i0, i1), the `asked` pairs ('a vs b') exempt."""
    force, pair = strongest_other_contact(frame, rows, asked)
    return {"max_penetration_m": deepest_penetration_m(frame, rows), "unasked_contact_N": force,
            "unasked_contact_pair": pair}


def subtask_table(log: RunLog, frame: pd.DataFrame, task: Task, adonis: Adonis, clearance_m: np.ndarray,
                  metrics: pd.DataFrame, *, final_targets_W: dict[int, np.ndarray] | None,
                  not_applicable: list[int], closest_pair: Callable[[int], str],
                  controls_palm_orientation: bool = True, cut: bool = False,
                  touches: list[AskedTouch] = ()) -> pd.DataFrame:
    """subtasks.csv: one row per subtask of the dance, in order.

    Columns: subtask, hand, start_s, end_s, duration_s, jerk_m2_s5, reached, goal_error (m for
    Cartesian goals or end-point targets, degrees for joint goals), applicable (False for subtasks
    the controller cannot do: no time, no jerk), palm_normal_error_deg, min_clearance_m (the smallest
    signed distance between two bodies not joined by a joint over the subtask, a touch asked for
    left out), closest_pair (that pair, named by `closest_pair` at the log's row where it was
    smallest), bell_correlation (the
    correlation of the subtask's speed profile with the minimum-jerk bell: near 1 for a single
    reach, lower where intermediate points make it several humps). `final_targets_W`, when given,
    are the end points a controller is judged by (the force field's final EPs) instead of the dance
    file's goals. `reached` checks the whole goal, position and (where the dance names one) the palm
    normal; for a controller that does not control the palm (`controls_palm_orientation` False) such
    a goal is judged on position, and goal_status says "position reached, palm not controlled".
    elbow_flexion_deg is the moving arm's elbow at the end; gaze_error_deg, where the step has a gaze
    (`!LookAt`), the angle between where the eyes look at the end and its target. A subtask with a second hand's goal
    (co-activation) is reached when both are, and (two moving hands) when they arrive within
    `ARRIVAL_GAP_S` of each other; one with an oscillation when it was kept as well
    (`evaluation.together`; the `TOGETHER_COLUMNS`). `collision` and `limit_hit` name two bodies
    that went into each other, or a joint driven into its limit, and when (`evaluation.body`); a
    step with either has goal_status `collided` or `hit_limit` whether its goal was reached or not.

    A run with self-contact (its log holds the contact meter's readings, `evaluation.contact`) has
    `CONTACT_COLUMNS` too: the deepest penetration of any pair over the step, and the strongest
    contact force between bodies not asked to touch then, with its pair; a step that asks for
    touches (`touches`, each judged over the step and its hold) has its moving hand's in the
    fields of its `TouchReading` as touch_<field> and touch_made (the other hand's as other_touch_...),
    and is reached only when they are made.

    `cut`: the log ends before the run did (a partial folder: interrupted, diverged, failed). The
    step it ends in is then `cut` (its numbers are of the part that ran; not reached, whatever its
    palm's place), and the steps after it that never began are `not started`; `not applicable` stays
    for the steps this controller cannot do.
    """
    measured = metrics.set_index("subtask")
    windows = subtask_windows(frame)
    logged = logged_pairs(frame.columns)  # a run with self-contact logs every pair's touch
    lower, upper = adonis.plant.GetPositionLowerLimits(), adonis.plant.GetPositionUpperLimits()
    rows = []

    def judged(s, hand: str, goal, q_end, i1) -> tuple[bool, float, float, bool]:
        """(reached, goal error, palm-normal error, palm ok) of one hand's goal at the subtask's end."""
        normal_error = palm_normal_error_deg(adonis, q_end, hand, goal)
        if final_targets_W is not None:
            error = float(np.linalg.norm(log.p_W_palm[hand][i1] - final_targets_W[s.id][hand]))
            palm_ok = not normal_error > PALM_NORMAL_TOLERANCE_DEG  # (NaN: none named)
            return (error <= FORCE_FIELD_TOLERANCE_M and (palm_ok or not controls_palm_orientation), error,
                    normal_error, palm_ok)
        result = check_goal(adonis, s, q_end, hand=hand, goal=goal)
        return result.reached, result.goal_error, normal_error, True

    for s in task.subtasks:
        row = {"subtask": s.id, "hand": s.hand, "start_s": np.nan, "end_s": np.nan, "duration_s": np.nan,
               "jerk_m2_s5": np.nan, "reached": False, "goal_error": np.nan,
               "applicable": s.id not in not_applicable, "palm_normal_error_deg": np.nan,
               "min_clearance_m": np.nan, "closest_pair": "", "bell_correlation": np.nan,
               "goal_status": "not applicable" if s.id in not_applicable else "not done", "elbow_flexion_deg": np.nan,
               "collision": "", "limit_hit": "", "gaze_error_deg": np.nan,
               **dict.fromkeys(TOGETHER_COLUMNS, np.nan)}
        if s.id in windows:
            i0, i1 = windows[s.id]
            row.update({k: measured.loc[s.id, k] for k in ("start_s", "end_s", "duration_s", "jerk_m2_s5")})
            q_end = log.q[i1]
            reached, error, normal_error, palm_ok = judged(s, s.hand, s.goal, q_end, i1)
            row.update(goal_error=error, palm_normal_error_deg=normal_error)
            t = log.time_s[i0:i1 + 1]
            if s.other_goal is not None:
                other_reached, other_error, other_normal, other_palm_ok = judged(s, s.other_hand, s.other_goal, q_end,
                                                                                 i1)
                gap_s = arrival_gap_s(t, *(log.p_W_palm[hand][i0:i1 + 1] for hand in (s.hand, s.other_hand)))
                row.update(other_hand=s.other_hand, other_reached=other_reached, other_goal_error=other_error,
                           other_palm_normal_error_deg=other_normal,
                           arrival_gap_s=gap_s, palm_gap_m=float(np.linalg.norm(
                               log.p_W_palm["right"][i1] - log.p_W_palm["left"][i1])))
                # Both reach, at the same moment (a held hand arrives at once: only moving hands are timed).
                moving = s.oscillation is None
                reached = reached and other_reached and (not moving or gap_s <= ARRIVAL_GAP_S)
                palm_ok = palm_ok and other_palm_ok
            if s.oscillation is not None:
                result = oscillation_result(s, t, log.q[i0:i1 + 1])
                row.update(result)
                reached = reached and result["oscillation_kept"]
            row["reached"] = reached
            row["collision"] = collision(log.time_s, clearance_m, closest_pair, i0, i1)
            row["limit_hit"] = limit_hits(log.time_s, log.q, lower, upper, i0, i1)
            row["goal_status"] = (body_status(row["collision"], row["limit_hit"])
                                  or ("position reached, palm not controlled" if reached and not palm_ok
                                      else "reached" if reached else "not reached"))
            row["elbow_flexion_deg"] = float(np.degrees(q_end[JOINT_NAMES.index(f"{s.hand}_elbow_flexion")]))
            row["gaze_error_deg"] = gaze_error_deg(adonis, q_end, s.gaze)
            closest = i0 + int(np.argmin(clearance_m[i0:i1 + 1]))
            row["min_clearance_m"] = float(clearance_m[closest])
            row["closest_pair"] = closest_pair(closest)
            row["bell_correlation"] = bell_correlation(log.time_s[i0:i1 + 1], log.v_W_palm[s.hand][i0:i1 + 1])
            if logged:
                during = [t for t in touches if t.rows[0] <= i1 and t.rows[1] > i0]
                row.update(contact_row(frame, (i0, i1 + 1), asked=[p for p in logged if frozenset(p.split(" vs "))
                                                                  in {t.bodies for t in during}]))
                for t in (t for t in touches if t.subtask == s.id):
                    reading = read_touch(frame, t)
                    prefix = "touch_" if t.hand == s.hand else "other_touch_"
                    columns = {**dataclasses.asdict(reading), "made": reading.made}
                    row.update({prefix + k: v for k, v in columns.items()})
                    if not reading.made and row["goal_status"] == "reached":
                        row.update(reached=False, goal_status="touch not made")
        rows.append(row)
    if cut:
        started = [row for row in rows if row["subtask"] in windows]
        last = max(started, key=lambda row: windows[row["subtask"]][0], default=None)
        for row in rows:
            if row is last:
                row.update(reached=False, goal_status="cut")
            elif row["applicable"] and row["subtask"] not in windows:
                row["goal_status"] = "not started"
    return pd.DataFrame(rows)


def evaluation_table(metrics: pd.DataFrame, subtasks: pd.DataFrame, task: Task) -> pd.DataFrame:
    """evaluation.csv: the evaluator's measures with the run's reached and goal error, a row (NaN)
    for every subtask the controller did not do."""
    full = pd.DataFrame({"subtask": [s.id for s in task.subtasks], "hand": [s.hand for s in task.subtasks]})
    merged = full.merge(metrics.drop(columns=["hand", "reached", "goal_error"]), on="subtask", how="left")
    merged["reached"] = subtasks["reached"].to_numpy()
    merged["goal_error"] = subtasks["goal_error"].to_numpy()
    merged["applicable"] = subtasks["applicable"].to_numpy()
    return merged[["subtask", "hand", *[c for c in EVALUATION_COLUMNS if c not in ("subtask", "hand")], "applicable"]]
