"""Touches read from a run's log: per pair of bodies, the normal force (N) and the penetration (m)
that the simulation's contact meter logged at every step (`sim.contact`).

A touch asked for by a step is judged over its hold: from the step's end until the same hand next
moves (or the log ends). It is made when the pair's force is above zero for at least
`TOUCH_HELD_FRACTION` of that hold; the readings are when it began (the first contact from the
step's start on), its peak and mean force over the hold, the impulse (the force's integral over
the hold), how fast the palm met the body (two palms: their relative speed) and the deepest
penetration of any pair during the step and its hold.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from adonis_drake.planning.plan_geometry import TOUCH_ZONE_M

FORCE_PREFIX = "contact_N/"
DEPTH_PREFIX = "contact_depth_m/"
# A touch is made when its pair pushes for at least this share of the step's hold.
TOUCH_HELD_FRACTION = 0.8
# The deepest a touch may press one body into another (the contact model's penetration).
MAX_PENETRATION_M = 0.002
# A touch held for less than this (the hand leaves at once) is judged over this long up to its end.
TOUCH_MIN_HOLD_S = 0.1


def pair_name(a: str, b: str) -> str:
    """The name of a body pair, as the clearance names it: 'a vs b'."""
    return f"{a} vs {b}"


def force_column(a: str, b: str) -> str:
    return FORCE_PREFIX + pair_name(a, b)


def depth_column(a: str, b: str) -> str:
    return DEPTH_PREFIX + pair_name(a, b)


def logged_pairs(columns) -> list[str]:
    """The pairs a log holds contact readings for ('a vs b'), in its column order."""
    return [c.removeprefix(FORCE_PREFIX) for c in columns if c.startswith(FORCE_PREFIX)]


@dataclass(frozen=True)
class AskedTouch:
    """A touch a step asks for (a goal's `touch`), with the log's rows it is judged over."""

    subtask: int
    hand: str
    body: str
    step: tuple[int, int]  # the step's rows [i0, i1)
    hold: tuple[int, int]  # from the step's end until the hand next moves (or the log ends)
    leave: int = 0  # the row after which the leaving palm is TOUCH_ZONE_M from where it held

    @property
    def bodies(self) -> frozenset[str]:
        return frozenset((f"{self.hand}_hand", self.body))

    @property
    def rows(self) -> tuple[int, int]:
        """The rows over which the pair may touch: the step, its hold and the way out."""
        return self.step[0], max(self.hold[1], self.leave)


def _same_place(a, b) -> bool:
    """Whether two goals put the palm at one place (a step that keeps a hand where it is)."""
    return (a is not None and b is not None and a.kind == b.kind == "cartesian" and a.landmark == b.landmark
            and np.allclose(a.offset_T_m, b.offset_T_m) and a.touch == b.touch)


def asked_touches(task, frame) -> list[AskedTouch]:
    """Every touch the dance asks for that the log performs, in order, judged over its hold: from
    the step's end (or, where the step keeps the hand on an earlier step's touch, e.g. an
    oscillation's held reaches, from its start) until the hand next goes elsewhere or the log ends,
    and at least the last `TOUCH_MIN_HOLD_S` up to then (a hand that leaves at once);
    its pair may touch over the step, the hold and the way out (while the palm is within
    `TOUCH_ZONE_M` of where it held, as the planner lets it)."""
    # Imported here: the contact meter names its columns from this module while a diagram is built,
    # which needs no pandas (~0.25 s to import; the metrics module imports it).
    from adonis_drake.evaluation.metrics import subtask_windows

    windows = subtask_windows(frame)
    n_rows = len(frame)
    time_s = frame["time_s"].to_numpy()
    out = []
    steps = [s for s in task.subtasks if s.id in windows]
    goals = [dict(s.hand_goals()) for s in steps]
    for k, s in enumerate(steps):
        i0, i1 = windows[s.id]
        for hand, goal in s.hand_goals():
            if not goal.touch:
                continue
            before = next((g[hand] for g in reversed(goals[:k]) if hand in g), None)
            after = next((windows[t.id][0] for t, g in zip(steps[k + 1:], goals[k + 1:], strict=True)
                          if hand in g and not _same_place(g[hand], goal)), n_rows)
            start = i0 if _same_place(before, goal) else i1 + 1
            end = max(after, start)
            if end - start < 2 or time_s[end - 1] - time_s[start] < TOUCH_MIN_HOLD_S:
                start = max(i0, int(np.searchsorted(time_s, time_s[end - 1] - TOUCH_MIN_HOLD_S)))
            hold = (start, end)
            p = frame[[f"{hand}_palm_{a}" for a in "xyz"]].to_numpy()[hold[1] - 1:]
            away = np.flatnonzero(np.linalg.norm(p - p[0], axis=1) > TOUCH_ZONE_M)
            leave = hold[1] - 1 + (int(away[0]) if len(away) else len(p))
            out.append(AskedTouch(s.id, hand, goal.touch, (i0, i1 + 1), hold, leave))
    return out


@dataclass(frozen=True)
class TouchReading:
    """A touch asked for by a step, read from the log (module docstring)."""

    pair: str
    began_s: float  # nan: never touched
    peak_N: float
    mean_N: float
    impulse_N_s: float
    held_fraction: float  # of the hold with force > 0
    # How fast the palm met the body when the touch began (of two palms, their relative speed), m/s.
    approach_m_s: float = float("nan")
    impact_N: float = 0.0  # the largest force from the step's start on: the landing's, where it is larger

    @property
    def made(self) -> bool:
        return self.held_fraction >= TOUCH_HELD_FRACTION


def read_touch(frame, touch: AskedTouch) -> TouchReading:
    """An asked touch read from a log with contact readings (its pair's force column)."""
    pair = next(p for p in logged_pairs(frame.columns) if frozenset(p.split(" vs ")) == touch.bodies)
    reading = touch_reading(frame["time_s"].to_numpy(), frame[FORCE_PREFIX + pair].to_numpy(), pair, touch.step,
                            touch.hold)
    if np.isnan(reading.began_s):
        return reading
    i = int(np.searchsorted(frame["time_s"].to_numpy(), reading.began_s))

    def palm_velocity(hand: str) -> np.ndarray:
        return frame[[f"{hand}_palm_v{a}" for a in "xyz"]].to_numpy()[i]
    v = palm_velocity(touch.hand)
    if touch.body.endswith("_hand"):  # the other palm moves too: how fast they closed
        v = v - palm_velocity(touch.body.removesuffix("_hand"))
    return dataclasses.replace(reading, approach_m_s=float(np.linalg.norm(v)))


def touch_reading(time_s: np.ndarray, force_N: np.ndarray, pair: str, step: tuple[int, int],
                  hold: tuple[int, int]) -> TouchReading:
    """The touch of one pair: `step` and `hold` are row ranges [i0, i1) of the log."""
    whole = force_N[step[0]:hold[1]]
    touching = np.flatnonzero(whole > 0.0)
    began = float(time_s[step[0] + touching[0]]) if len(touching) else float("nan")
    impact = float(whole.max()) if len(whole) else 0.0
    f, t = force_N[hold[0]:hold[1]], time_s[hold[0]:hold[1]]
    if len(f) == 0:
        return TouchReading(pair, began, 0.0, 0.0, 0.0, 0.0, impact_N=impact)
    impulse = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t))) if len(f) > 1 else 0.0
    return TouchReading(pair, began, float(f.max()), float(f.mean()), impulse, float(np.mean(f > 0.0)),
                        impact_N=impact)


def deepest_penetration_m(frame, rows: tuple[int, int]) -> float:
    """The deepest penetration of any pair over the rows [i0, i1) (0 without contact readings)."""
    columns = [c for c in frame.columns if c.startswith(DEPTH_PREFIX)]
    if not columns or rows[1] <= rows[0]:
        return 0.0
    return float(frame[columns].iloc[rows[0]:rows[1]].to_numpy().max())


def strongest_other_contact(frame, rows: tuple[int, int], asked: list[str]) -> tuple[float, str]:
    """(the largest force N, its pair) over the rows [i0, i1) among the pairs not in `asked`."""
    best, which = 0.0, ""
    for pair in logged_pairs(frame.columns):
        if pair in asked:
            continue
        peak = float(frame[FORCE_PREFIX + pair].iloc[rows[0]:rows[1]].max()) if rows[1] > rows[0] else 0.0
        if peak > best:
            best, which = peak, pair
    return best, which
