"""The goals of a subtask besides its moving hand's: the other hand's goal (co-activation), when
the two hands arrived, and how an oscillation (a maintenance goal) went, from a run's log.

A two-hand subtask is reached at the same moment when both palms arrive within
`ARRIVAL_GAP_S` of each other; an oscillation is kept when its frequency is within
`FREQUENCY_TOLERANCE` and its amplitude within `AMPLITUDE_TOLERANCE` of the request, on every
joint it moves (the bounds of the motor-primitives issue).
"""

import math

import numpy as np

from adonis_drake.evaluation.metrics import oscillation_measures
from adonis_drake.model import JOINT_NAMES
from adonis_drake.tasks import Subtask

ARRIVAL_RADIUS_M = 0.01  # a palm has arrived once it stays this close to where the subtask ends it
ARRIVAL_GAP_S = 0.1
FREQUENCY_TOLERANCE = 0.05  # relative
AMPLITUDE_TOLERANCE = 0.20  # relative
# A joint that moved less than this fraction of its requested amplitude did not oscillate: it has no
# frequency to measure (a spectrum of a still joint peaks near 0 Hz, e.g. -1e-5).
NO_OSCILLATION_RATIO = 0.1


def arrival_time(t: np.ndarray, p: np.ndarray) -> float:
    """The first time after which the path p (N, 3) stays within `ARRIVAL_RADIUS_M` of its end."""
    far = np.flatnonzero(np.linalg.norm(p - p[-1], axis=1) > ARRIVAL_RADIUS_M)
    return float(t[0] if len(far) == 0 else t[min(far[-1] + 1, len(t) - 1)])


def arrival_gap_s(t: np.ndarray, p_a: np.ndarray, p_b: np.ndarray) -> float:
    """How far apart (s) two palms' paths arrive (`arrival_time`), to the nanosecond: the log's
    times are sums of its step, so two arrivals 100 steps of 1 ms apart differ by
    0.10000000000000142 s, which is later than `ARRIVAL_GAP_S` by rounding alone."""
    return round(abs(arrival_time(t, p_a) - arrival_time(t, p_b)), 9)


def oscillation_result(subtask: Subtask, t: np.ndarray, q: np.ndarray) -> dict:
    """subtasks.csv's oscillation columns from the logged joints q (N, 20) over the subtask: the
    achieved frequency (FFT), the amplitude ratio (achieved / requested) of the joint farthest from
    its request, the largest squared jerk per cycle of a joint (rad^2/s^5), whether it was kept, and
    where it was not, why (`oscillation_note`). A joint that moved less than NO_OSCILLATION_RATIO
    of its amplitude did not oscillate: the frequency is NaN, and the note says so."""
    osc = subtask.oscillation
    worst_f, worst_a, jerk, kept = 0.0, 1.0, 0.0, True
    frequency, notes = float("nan"), []
    for name, amplitude_deg in osc.amplitudes_deg.items():
        m = oscillation_measures(t, q[:, JOINT_NAMES.index(name)], osc.cycles, osc.ramp_cycles)
        ratio = math.degrees(m.amplitude) / amplitude_deg
        if abs(ratio - 1) >= abs(worst_a - 1):
            worst_a = ratio
        jerk = max(jerk, m.squared_jerk_per_cycle)
        if ratio < NO_OSCILLATION_RATIO:
            kept = False
            notes.append(f"{name} did not oscillate: it moved {ratio:.0%} of its {amplitude_deg:g} deg")
            continue
        f_error = abs(m.frequency_hz - osc.frequency_hz) / osc.frequency_hz
        if f_error >= worst_f:
            worst_f, frequency = f_error, m.frequency_hz
        if f_error > FREQUENCY_TOLERANCE or abs(ratio - 1) > AMPLITUDE_TOLERANCE:
            kept = False
            notes.append(f"{name} at {m.frequency_hz:.3g} Hz ({osc.frequency_hz:g} asked) and {ratio:.0%} of its "
                         f"{amplitude_deg:g} deg")
    return {"oscillation_frequency_hz": frequency, "oscillation_requested_hz": osc.frequency_hz,
            "oscillation_amplitude_ratio": worst_a, "oscillation_jerk_per_cycle": jerk, "oscillation_kept": kept,
            "oscillation_note": "; ".join(notes)}
