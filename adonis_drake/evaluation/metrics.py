"""Evaluation of a run log, pure numpy/pandas: segment by subtask, squared jerk, duration, smoothness.

Input is a table with the run log's columns (time_s, subtask, <hand>_palm_x/y/z and, when the
source has them, <hand>_palm_vx/vy/vz), so a log from another simulator or from motion capture
is evaluated the same way.

Differentiation: with palm velocities in the log (the simulator writes them, exactly J(q) v of
the discrete state), acceleration and jerk are the first and second central differences of the
velocity; without them, jerk is the five-point central third difference of position. Both are
second-order accurate; on the analytic minimum-jerk reach they converge to 720 D^2/T^5 (tests).
"""

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from adonis_drake.planning.minimum_jerk import via_point_bound

HANDS = ("right", "left")


def jerk_from_position(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """x''' at the samples of a uniformly sampled (N, 3) path; the two samples at each end are
    one-sided copies of their neighbours."""
    h = _uniform_step(t)
    p = np.asarray(p, dtype=float)
    j = np.zeros_like(p)
    if len(p) < 5:
        return j
    j[2:-2] = (p[4:] - 2 * p[3:-1] + 2 * p[1:-3] - p[:-4]) / (2 * h**3)
    j[:2], j[-2:] = j[2], j[-3]
    return j


def jerk_from_velocity(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """x''' at the samples from a uniformly sampled (N, 3) velocity: second central difference."""
    h = _uniform_step(t)
    v = np.asarray(v, dtype=float)
    j = np.zeros_like(v)
    if len(v) < 3:
        return j
    j[1:-1] = (v[2:] - 2 * v[1:-1] + v[:-2]) / h**2
    j[0], j[-1] = j[1], j[-2]
    return j


def _uniform_step(t: np.ndarray) -> float:
    t = np.asarray(t, dtype=float)
    dt = np.diff(t)
    if len(dt) == 0:
        return 1.0
    h = float(np.median(dt))
    if not np.allclose(dt, h, rtol=1e-6, atol=1e-9):
        raise ValueError("jerk needs uniformly sampled time_s (a fixed-step log)")
    return h


def squared_jerk(t: np.ndarray, p: np.ndarray, v: np.ndarray | None = None) -> float:
    """Integral of |x'''|^2 dt over the samples, m^2/s^5 (trapezoid rule)."""
    j = jerk_from_velocity(t, v) if v is not None else jerk_from_position(t, p)
    return float(np.trapezoid(np.sum(j * j, axis=1), t))


def min_jerk_position(t: np.ndarray, duration: float, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Flash & Hogan (1985) rest-to-rest minimum-jerk path from p0 to p1 in `duration`, (N, 3)."""
    tau = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)[:, None]
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    return np.asarray(p0) + (np.asarray(p1) - np.asarray(p0)) * s


def min_jerk_velocity(t: np.ndarray, duration: float, p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """Velocity of `min_jerk_position`, (N, 3)."""
    tau = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)[:, None]
    ds = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / duration
    return (np.asarray(p1) - np.asarray(p0)) * ds


def subtask_windows(log: pd.DataFrame) -> dict[int, tuple[int, int]]:
    """Sample index ranges [i0, i1] of each subtask: its samples plus the first one after it."""
    sub = log["subtask"].to_numpy().astype(int)
    out = {}
    for k in sorted(set(sub) - {0}):
        idx = np.flatnonzero(sub == k)
        i0, i1 = int(idx[0]), int(idx[-1])
        out[k] = (i0, min(i1 + 1, len(sub) - 1))
    return out


def palm_path(log: pd.DataFrame, hand: str, i0: int = 0, i1: int | None = None):
    """(t, p, v) of a hand's palm over samples i0..i1 inclusive; v is None if the log has none."""
    sl = slice(i0, None if i1 is None else i1 + 1)
    t = log["time_s"].to_numpy()[sl]
    p = log[[f"{hand}_palm_{a}" for a in "xyz"]].to_numpy()[sl]
    vcols = [f"{hand}_palm_v{a}" for a in "xyz"]
    v = log[vcols].to_numpy()[sl] if all(c in log.columns for c in vcols) else None
    return t, p, v


def min_jerk_speed_shape(n: int) -> np.ndarray:
    """The minimum-jerk speed profile 30 tau^2 (1 - tau)^2 at n evenly spaced tau in [0, 1]."""
    tau = np.linspace(0.0, 1.0, n)
    return 30 * tau**2 * (1 - tau) ** 2


def bell_correlation(t: np.ndarray, v: np.ndarray, n: int = 101) -> float:
    """Pearson correlation of a reach's speed profile (time normalised to [0, 1]) with the
    minimum-jerk bell: 1 for a minimum-jerk reach, lower for skewed or multi-peaked ones."""
    speed = np.linalg.norm(np.asarray(v, dtype=float), axis=1)
    t = np.asarray(t, dtype=float)
    if len(t) < 3 or t[-1] <= t[0] or np.ptp(speed) == 0:
        return float("nan")
    grid = np.linspace(t[0], t[-1], n)
    return float(np.corrcoef(np.interp(grid, t, speed), min_jerk_speed_shape(n))[0, 1])


def palm_speed(t: np.ndarray, p: np.ndarray, v: np.ndarray | None) -> np.ndarray:
    """|v| of the palm: from the logged velocity when there is one, else central differences of p."""
    if v is None:
        v = np.gradient(np.asarray(p, dtype=float), np.asarray(t, dtype=float), axis=0)
    return np.linalg.norm(v, axis=1)


def dimensionless_jerk(jerk_m2_s5: float, duration_s: float, amplitude_m: float) -> float:
    """Hogan & Sternad (2009): DJ = T^5 / A^2 * integral |x'''|^2 dt; 720 for a minimum-jerk reach."""
    if amplitude_m <= 0 or duration_s <= 0:
        return float("nan")
    return jerk_m2_s5 * duration_s**5 / amplitude_m**2


def sparc(speed: np.ndarray, sample_rate_hz: float, *, cutoff_hz: float = 10.0, threshold: float = 0.05,
          pad_level: int = 4) -> float:
    """Spectral arc length (Balasubramanian et al. 2015) of a speed profile; closer to 0 is smoother.

    The speed's Fourier magnitude (zero-padded FFT) is normalised by its value at 0 Hz; the arc
    length is taken up to the last frequency below `cutoff_hz` where it is still above `threshold`,
    with frequency normalised by that band.
    """
    speed = np.asarray(speed, dtype=float)
    if len(speed) < 4 or not np.any(speed > 0):
        return float("nan")
    nfft = int(2 ** (np.ceil(np.log2(len(speed))) + pad_level))
    freq = np.arange(nfft) * sample_rate_hz / nfft
    magnitude = np.abs(np.fft.fft(speed, nfft))
    magnitude = magnitude / magnitude[0]
    band = freq <= cutoff_hz
    f_sel, m_sel = freq[band], magnitude[band]
    above = np.flatnonzero(m_sel >= threshold)
    f_sel, m_sel = f_sel[: above[-1] + 1], m_sel[: above[-1] + 1]
    if len(f_sel) < 2:
        return float("nan")
    df = np.diff(f_sel) / (f_sel[-1] - f_sel[0])
    return float(-np.sum(np.sqrt(df**2 + np.diff(m_sel) ** 2)))


# Where one subtask hands over to the next, a controller's switch can put a short burst of jerk in the
# first and last milliseconds of a window (the force field: 69 % of subtask 13's jerk in its first
# 10 ms), which measures the switch, not the movement: `jerk_inner_m2_s5` leaves this much out at
# each end.
HANDOVER_S = 0.01


def movement_metrics(t: np.ndarray, p: np.ndarray, v: np.ndarray | None = None) -> dict[str, float]:
    """Duration, squared jerk (also without the first and last HANDOVER_S), path length, straight
    distance, minimum-jerk bound, DJ, LDLJ, SPARC and peak speed of one movement. DJ and LDLJ use the
    path length as the amplitude (= the distance for a straight reach; robust for paths through via
    points that end near where they began)."""
    t = np.asarray(t, dtype=float)
    p = np.asarray(p, dtype=float)
    duration = float(t[-1] - t[0])
    jerk = squared_jerk(t, p, v)
    path = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    distance = float(np.linalg.norm(p[-1] - p[0]))
    speed = palm_speed(t, p, v)
    dj = dimensionless_jerk(jerk, duration, path)
    inner = (t >= t[0] + HANDOVER_S - 1e-9) & (t <= t[-1] - HANDOVER_S + 1e-9)
    jerk_inner = (squared_jerk(t[inner], p[inner], None if v is None else np.asarray(v)[inner])
                  if duration > 4 * HANDOVER_S else float("nan"))
    return {
        "duration_s": duration,
        "jerk_m2_s5": jerk,
        "jerk_inner_m2_s5": jerk_inner,
        "path_length_m": path,
        "distance_m": distance,
        "min_jerk_bound_m2_s5": 720.0 * distance**2 / duration**5 if duration > 0 else float("nan"),
        "dimensionless_jerk": dj,
        "ldlj": -float(np.log(dj)) if dj > 0 else float("nan"),
        "sparc": sparc(speed, 1.0 / _uniform_step(t)),
        "peak_speed_m_s": float(np.max(speed)),
    }


EVALUATION_COLUMNS = ["subtask", "hand", "start_s", "end_s", "duration_s", "jerk_m2_s5", "jerk_inner_m2_s5",
                      "path_length_m",
                      "distance_m", "min_jerk_bound_m2_s5", "via_bound_m2_s5", "jerk_over_via_bound",
                      "dimensionless_jerk", "ldlj", "sparc", "peak_speed_m_s", "reached", "goal_error",
                      "min_clearance_m"]


def evaluate_log(log: pd.DataFrame, hands: dict[int, str], goals: pd.DataFrame | None = None,
                 via_points_W: dict[int, np.ndarray] | None = None) -> pd.DataFrame:
    """One row per subtask of the log (the columns of `EVALUATION_COLUMNS`).

    `hands` maps subtask id to its moving hand. `reached`/`goal_error` come from `goals` (a table
    with those columns by subtask, e.g. a run's subtasks.csv) when given, else NaN; the clearance
    from the log's `min_clearance_m` column when it has one. With the plan's `via_points_W` (by
    subtask id, (k, 3)), `via_bound_m2_s5` is the least squared jerk of a move from where the palm
    began through those points to where it ended in the same time (`planning.minimum_jerk.via_point_bound`)
    and `jerk_over_via_bound` the ratio: the naturalness figure; NaN for subtasks without an entry.
    """
    rows = []
    for k, (i0, i1) in subtask_windows(log).items():
        t, p, v = palm_path(log, hands[k], i0, i1)
        row = {"subtask": k, "hand": hands[k], "start_s": float(t[0]), "end_s": float(t[-1])}
        row.update(movement_metrics(t, p, v))
        row["via_bound_m2_s5"] = row["jerk_over_via_bound"] = np.nan
        if via_points_W is not None and k in via_points_W:
            bound, _ = via_point_bound(p[0], via_points_W[k], p[-1], row["duration_s"])
            row["via_bound_m2_s5"], row["jerk_over_via_bound"] = bound, row["jerk_m2_s5"] / bound
        row["reached"] = bool(goals.set_index("subtask").loc[k, "reached"]) if goals is not None else np.nan
        row["goal_error"] = float(goals.set_index("subtask").loc[k, "goal_error"]) if goals is not None else np.nan
        row["min_clearance_m"] = (float(log["min_clearance_m"].to_numpy()[i0:i1 + 1].min())
                                  if "min_clearance_m" in log.columns else np.nan)
        rows.append(row)
    return pd.DataFrame(rows, columns=EVALUATION_COLUMNS)


@dataclass(frozen=True)
class OscillationMeasures:
    """How a coordinate oscillated (a maintenance goal): what the motor-primitives issue reports."""

    frequency_hz: float  # the dominant frequency of the detrended signal
    amplitude: float  # half the peak-to-peak of one cycle, median over the full-amplitude cycles
    squared_jerk_per_cycle: float  # integral of x'''^2 over the run, divided by the number of cycles


def oscillation_measures(t: np.ndarray, x: np.ndarray, cycles: int, ramp_cycles: float = 0.0,
                         pad: int = 16) -> OscillationMeasures:
    """Frequency (peak of the zero-padded FFT of the mean-removed signal, refined by a parabola
    through the three bins around it), amplitude (half the peak-to-peak of each cycle between the
    onset and offset ramps, the median) and squared jerk per cycle of a uniformly sampled
    coordinate x(t) (a joint angle or a hand coordinate) that oscillated `cycles` times."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    h = _uniform_step(t)
    centred = (x - x.mean()) * np.hanning(len(x))
    spectrum = np.abs(np.fft.rfft(centred, n=pad * len(x)))
    k = int(np.argmax(spectrum[1:])) + 1
    a, b, c = spectrum[k - 1], spectrum[k], spectrum[min(k + 1, len(spectrum) - 1)]
    if k < len(spectrum) - 1 and a - 2 * b + c != 0:  # the parabola's vertex between bins (a still signal: none)
        k = k + 0.5 * (a - c) / (a - 2 * b + c)
    frequency = float(k / (pad * len(x) * h))
    period = (t[-1] - t[0]) / cycles
    full = [(t[0] + (ramp_cycles + i) * period, t[0] + (ramp_cycles + i + 1) * period)
            for i in range(int(math.floor(cycles - 2 * ramp_cycles + 1e-9)))]
    halves = [0.5 * float(np.ptp(x[(t >= lo) & (t <= hi)])) for lo, hi in full]
    amplitude = float(np.median(halves)) if halves else 0.5 * float(np.ptp(x))
    jerk = jerk_from_position(t, x[:, None])[:, 0]
    return OscillationMeasures(frequency_hz=frequency, amplitude=amplitude,
                               squared_jerk_per_cycle=float(np.trapezoid(jerk * jerk, t)) / cycles)
