"""The maintenance-goal measures (evaluation.metrics.oscillation_measures) on analytic signals:
a sinusoid with smooth onset and offset of known frequency and amplitude, whose squared jerk per
cycle is known in closed form where the amplitude is constant."""

import math

import numpy as np
import pytest

from adonis_drake.evaluation.metrics import oscillation_measures


def _ramped_sine(f_hz, amplitude, cycles, ramp_cycles, dt=1e-3, phase=0.3, offset=0.1):
    """x = offset + A w(t) sin(2 pi f t + phase), w a cosine ramp over `ramp_cycles` at each end."""
    T = cycles / f_hz
    t = np.arange(0.0, T + dt / 2, dt)
    ramp = ramp_cycles / f_hz
    w = np.ones_like(t)
    if ramp > 0:
        w = np.minimum(1.0, np.minimum(t, T - t) / ramp)
        w = 0.5 - 0.5 * np.cos(np.pi * w)
    return t, offset + amplitude * w * np.sin(2 * np.pi * f_hz * t + phase)


@pytest.mark.oracle
@pytest.mark.parametrize("f_hz,amplitude,cycles", [(0.5, math.radians(8), 3), (0.8, 0.05, 5), (0.3, 0.2, 2)])
def test_frequency_and_amplitude_of_a_ramped_sinusoid(f_hz, amplitude, cycles):
    t, x = _ramped_sine(f_hz, amplitude, cycles, ramp_cycles=0.5)
    m = oscillation_measures(t, x, cycles, ramp_cycles=0.5)
    assert m.frequency_hz == pytest.approx(f_hz, rel=0.01)
    assert m.amplitude == pytest.approx(amplitude, rel=0.01)


@pytest.mark.oracle
def test_squared_jerk_per_cycle_of_a_steady_sinusoid_is_the_closed_form():
    """x = A sin(w t): x''' = -A w^3 cos(w t), so one cycle's integral of x'''^2 is A^2 w^6 / (2 f)."""
    f_hz, amplitude, cycles = 0.5, 0.1, 4
    t, x = _ramped_sine(f_hz, amplitude, cycles, ramp_cycles=0.0, phase=0.0, offset=0.0)
    w = 2 * np.pi * f_hz
    m = oscillation_measures(t, x, cycles)
    assert m.squared_jerk_per_cycle == pytest.approx(amplitude**2 * w**6 / (2 * f_hz), rel=1e-3)
    assert m.amplitude == pytest.approx(amplitude, rel=1e-4)


def test_a_slower_oscillation_is_told_from_the_request():
    """A signal at 0.45 Hz is measured at 0.45 Hz, not at a requested 0.5 Hz: 10% off, beyond the
    issue's 5% tolerance, so a check against the request can fail."""
    t, x = _ramped_sine(0.45, 0.1, 3, ramp_cycles=0.5)
    m = oscillation_measures(t, x, 3, ramp_cycles=0.5)
    assert abs(m.frequency_hz / 0.5 - 1) > 0.05


def test_two_palms_arriving_exactly_the_gap_apart_on_the_logs_grid_arrive_together():
    """Two straight moves on a 1 ms log (times as the simulator's steps sum them), the second
    ending exactly ARRIVAL_GAP_S (100 steps) after the first: their gap is that bound, not 1.4e-15 s
    over it (a new user's two-hand step under the force field read "not reached" for that)."""
    from adonis_drake.evaluation.together import ARRIVAL_GAP_S, arrival_gap_s

    t = np.cumsum(np.full(3000, 0.001)) - 0.001
    # The first arrival whose 100 samples later is more than ARRIVAL_GAP_S later by the grid's rounding.
    first = next(i for i in range(len(t) - 100) if t[i + 100] - t[i] > ARRIVAL_GAP_S)
    a, b = (np.where((np.arange(len(t)) >= i)[:, None], [0.3, 0.0, 0.0], [0.0, 0.0, 0.0]) for i in (first, first + 100))
    assert arrival_gap_s(t, a, b) == ARRIVAL_GAP_S


@pytest.mark.oracle
def test_the_arrival_time_is_when_a_path_last_enters_its_end_radius():
    from adonis_drake.evaluation.together import ARRIVAL_RADIUS_M, arrival_time

    t = np.linspace(0.0, 1.0, 1001)
    x = np.minimum(t / 0.6, 1.0) * 0.2  # a straight move of 20 cm, ending at 0.6 s
    p = np.column_stack([x, np.zeros_like(t), np.zeros_like(t)])
    want = 0.6 * (0.2 - ARRIVAL_RADIUS_M) / 0.2  # where it comes within the radius of its end
    assert abs(arrival_time(t, p) - want) <= 1e-3 + 1e-9


@pytest.mark.oracle
def test_an_oscillation_is_kept_within_the_issues_bounds_and_not_beyond():
    """oscillation_result on logged joints that oscillate as requested, then 7% fast and 25% small."""
    from adonis_drake.evaluation.together import oscillation_result
    from adonis_drake.model import JOINT_NAMES
    from adonis_drake.tasks import Goal, Subtask
    from adonis_drake.tasks.schema import Oscillate

    osc = Oscillate(amplitudes_deg={"waist_flexion": 8.0}, frequency_hz=0.5, cycles=3)
    subtask = Subtask(id=13, hand="right", duration_s=6.0, goal=Goal(kind="joint_posture"), oscillation=osc)
    t = np.arange(0.0, 6.0 + 1e-9, 1e-3)
    q = np.zeros((len(t), len(JOINT_NAMES)))
    i = JOINT_NAMES.index("waist_flexion")
    for scale_f, scale_a, kept in ((1.0, 1.0, True), (1.07, 1.0, False), (1.0, 0.75, False)):
        q[:, i] = [osc.angles_rad(tau * scale_f, {"waist_flexion": 0.0})["waist_flexion"] * scale_a
                   if tau * scale_f <= 6.0 else 0.0 for tau in t]
        result = oscillation_result(subtask, t, q)
        assert result["oscillation_kept"] is kept, (scale_f, scale_a, result)
    q[:, i] = [osc.angles_rad(tau, {"waist_flexion": 0.0})["waist_flexion"] for tau in t]
    result = oscillation_result(subtask, t, q)
    assert abs(result["oscillation_frequency_hz"] - 0.5) < 0.01
    assert abs(result["oscillation_amplitude_ratio"] - 1) < 0.01
    assert math.isfinite(result["oscillation_jerk_per_cycle"])


@pytest.mark.oracle
def test_a_joint_that_did_not_oscillate_has_no_frequency_and_says_so():
    """A wave whose joint stayed pinned (e.g. at a limit): no frequency (not the spectrum's peak
    near 0 Hz), not kept, and the note names the joint and how little it moved; a wave 25 % small
    is named with its numbers."""
    from adonis_drake.evaluation.together import oscillation_result
    from adonis_drake.model import JOINT_NAMES
    from adonis_drake.tasks import Goal, Subtask
    from adonis_drake.tasks.schema import Oscillate

    osc = Oscillate(amplitudes_deg={"right_elbow_flexion": 20.0}, frequency_hz=1.0, cycles=3)
    subtask = Subtask(id=3, hand="right", duration_s=3.0, goal=Goal(kind="joint_posture"), oscillation=osc)
    t = np.arange(0.0, 3.0 + 1e-9, 1e-3)
    q = np.zeros((len(t), len(JOINT_NAMES)))
    i = JOINT_NAMES.index("right_elbow_flexion")
    q[:, i] = math.radians(150.0)  # pinned at its limit
    result = oscillation_result(subtask, t, q)
    assert math.isnan(result["oscillation_frequency_hz"]) and result["oscillation_kept"] is False
    assert result["oscillation_note"] == "right_elbow_flexion did not oscillate: it moved 0% of its 20 deg"
    q[:, i] = [0.75 * osc.angles_rad(tau, {"right_elbow_flexion": 0.0})["right_elbow_flexion"] for tau in t]
    result = oscillation_result(subtask, t, q)
    assert result["oscillation_kept"] is False
    assert result["oscillation_note"].startswith("right_elbow_flexion at 1 Hz (1 asked) and 75% of its 20 deg")
