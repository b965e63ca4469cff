"""Touches read from a run's log: per pair of bodies, the normal force (N) and the penetration (m)
that the simulation's contact meter logged at every step (`sim.contact`).

A touch asked for by a step is judged over its hold: from the step's end until the same hand next
moves (or the log ends). It is made when the pair's force is above zero for at least
`TOUCH_HELD_FRACTION` of that hold; the readings are when it began (the first contact from the
step's start on), its peak and mean force over the hold, the impulse (the force's integral over
the hold) and the deepest penetration of any pair during the step and its hold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FORCE_PREFIX = "contact_N/"
DEPTH_PREFIX = "contact_depth_m/"
# A touch is made when its pair pushes for at least this share of the step's hold.
TOUCH_HELD_FRACTION = 0.8
# The deepest a touch may press one body into another (the contact model's penetration).
MAX_PENETRATION_M = 0.002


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


def same_pair(logged: str, a: str, b: str) -> bool:
    """Whether the logged pair 'x vs y' is the bodies a and b, in either order."""
    return set(logged.split(" vs ")) == {a, b}


@dataclass(frozen=True)
class TouchReading:
    """A touch asked for by a step, read from the log (module docstring)."""

    pair: str
    began_s: float  # nan: never touched
    peak_N: float
    mean_N: float
    impulse_N_s: float
    held_fraction: float  # of the hold with force > 0

    @property
    def made(self) -> bool:
        return self.held_fraction >= TOUCH_HELD_FRACTION


def touch_reading(time_s: np.ndarray, force_N: np.ndarray, pair: str, step: tuple[int, int],
                  hold: tuple[int, int]) -> TouchReading:
    """The touch of one pair: `step` and `hold` are row ranges [i0, i1) of the log."""
    touching = np.flatnonzero(force_N[step[0]:hold[1]] > 0.0)
    began = float(time_s[step[0] + touching[0]]) if len(touching) else float("nan")
    f, t = force_N[hold[0]:hold[1]], time_s[hold[0]:hold[1]]
    if len(f) == 0:
        return TouchReading(pair, began, 0.0, 0.0, 0.0, 0.0)
    impulse = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t))) if len(f) > 1 else 0.0
    return TouchReading(pair, began, float(f.max()), float(f.mean()), impulse, float(np.mean(f > 0.0)))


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
