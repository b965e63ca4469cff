"""Every run checks the body: no two parts through each other, no joint driven into its limit.

The plans keep every pair of body parts 1 cm apart at key postures and every joint `LIMIT_SLACK_DEG`
(2 deg) inside its limits, so a run that breaks either did so in the controller, and says so: the
step's `goal_status` becomes `collided` or `hit_limit` (or both), its `collision` and `limit_hit`
columns name the bodies or the joint and when, the run prints one warning line per problem and
records them in its manifest, and `run --strict` exits 1.
"""

import math

import numpy as np

from adonis_drake.model import JOINT_NAMES

# A joint this close to a limit, or past it, was driven into it (SAP's limit constraint is
# compliant, so a joint pushed into its stop sits a little past it).
HIT_LIMIT_DEG = 0.5


def collision(time_s: np.ndarray, clearance_m: np.ndarray, pair_at, i0: int, i1: int) -> str:
    """Rows i0..i1 of a run: "" when every pair stays apart (signed distance >= 0), else where two
    bodies went deepest into each other, e.g. "right_forearm vs torso 0.45 cm deep at 12.310 s";
    `pair_at(row)` names the closest pair at a row."""
    deepest = i0 + int(np.argmin(clearance_m[i0:i1 + 1]))
    if not clearance_m[deepest] < 0.0:
        return ""
    return f"{pair_at(deepest)} {-100 * clearance_m[deepest]:.2f} cm deep at {time_s[deepest]:.3f} s"


def limit_hits(time_s: np.ndarray, q: np.ndarray, lower: np.ndarray, upper: np.ndarray, i0: int, i1: int) -> str:
    """Rows i0..i1 of a run: "" when every joint stays more than HIT_LIMIT_DEG inside its limits,
    else each joint that came closer (or past), at the first row it did, e.g. "right_elbow_flexion
    at its upper limit (150.0 deg) at 12.400 s"; several joined by "; "."""
    margin = math.radians(HIT_LIMIT_DEG)
    window = q[i0:i1 + 1]
    hits = []
    for j, name in enumerate(JOINT_NAMES):
        for side, limit, beyond in (("lower", lower[j], window[:, j] <= lower[j] + margin),
                                    ("upper", upper[j], window[:, j] >= upper[j] - margin)):
            if np.isfinite(limit) and beyond.any():
                first = i0 + int(np.argmax(beyond))
                hits.append(f"{name} at its {side} limit ({math.degrees(limit):.1f} deg) at {time_s[first]:.3f} s")
    return "; ".join(hits)


def body_status(collided: str, hit_limit: str) -> str:
    """The goal_status of a step with body problems ("" when it has none)."""
    return ", ".join(kind for kind, text in (("collided", collided), ("hit_limit", hit_limit)) if text)


def body_problems(table) -> list[dict]:
    """The problems in a subtasks table, one entry per problem: {subtask, problem, detail}."""
    return [{"subtask": int(row.subtask), "problem": problem, "detail": detail}
            for row in table.itertuples() for problem, detail in (("collided", row.collision),
                                                                   ("hit_limit", row.limit_hit))
            if isinstance(detail, str) and detail]


def warning_lines(table) -> list[str]:
    """One line per problem, for the end of a run's output."""
    return [f"warning: subtask {p['subtask']} {p['problem']}: {p['detail']}" for p in body_problems(table)]
