"""Squared jerk on the analytic minimum-jerk reach (Flash & Hogan 1985): 720 D^2 / T^5."""

import numpy as np
import pytest

from adonis_drake.evaluation.metrics import min_jerk_position, min_jerk_velocity, squared_jerk

D_M, T_S = 0.3, 1.0
P0, P1 = np.array([0.1, -0.2, 1.0]), np.array([0.1, -0.2, 1.0]) + D_M * np.array([0.6, 0.0, 0.8])
EXPECTED = 720 * D_M**2 / T_S**5  # 64.8 m^2/s^5 (REFERENCE.md section 2)


def _reach(h):
    t = np.arange(0.0, T_S + h / 2, h)
    return t, min_jerk_position(t, T_S, P0, P1), min_jerk_velocity(t, T_S, P0, P1)


@pytest.mark.parametrize("route", ["position", "velocity"])
def test_min_jerk_cost_within_one_percent_at_log_rate(route):
    t, p, v = _reach(1e-3)  # the log's 1 ms sampling
    cost = squared_jerk(t, p, v if route == "velocity" else None)
    assert cost == pytest.approx(EXPECTED, rel=0.01)


@pytest.mark.parametrize("route", ["position", "velocity"])
def test_min_jerk_cost_converges_as_sampling_gets_finer(route):
    errors = []
    for h in (4e-3, 2e-3, 1e-3, 5e-4):
        t, p, v = _reach(h)
        errors.append(abs(squared_jerk(t, p, v if route == "velocity" else None) - EXPECTED))
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 0.002 * EXPECTED


def test_jerk_scales_as_distance_squared_over_duration_to_the_fifth():
    t, p, _ = _reach(1e-3)
    t2 = np.arange(0.0, 2 * T_S + 5e-4, 1e-3)
    p2 = min_jerk_position(t2, 2 * T_S, P0, P0 + 2 * (P1 - P0))
    assert squared_jerk(t2, p2) == pytest.approx(squared_jerk(t, p) * 4 / 32, rel=0.01)


def test_non_uniform_sampling_is_refused():
    t = np.array([0.0, 0.001, 0.003, 0.004, 0.005, 0.006])
    with pytest.raises(ValueError, match="uniformly"):
        squared_jerk(t, np.zeros((6, 3)))


def _metrics(t, p, v=None):
    from adonis_drake.evaluation.metrics import movement_metrics

    return movement_metrics(t, p, v)


def test_min_jerk_reach_scores_dj_720_and_ldlj_minus_ln_720():
    t, p, v = _reach(1e-3)
    m = _metrics(t, p, v)
    assert m["jerk_m2_s5"] == pytest.approx(m["min_jerk_bound_m2_s5"], rel=0.01)
    assert m["dimensionless_jerk"] == pytest.approx(720.0, rel=0.01)
    assert m["ldlj"] == pytest.approx(-np.log(720.0), rel=0.01)
    assert m["peak_speed_m_s"] == pytest.approx(1.875 * D_M / T_S, rel=1e-3)
    assert m["path_length_m"] == pytest.approx(D_M, rel=1e-6) and m["distance_m"] == pytest.approx(D_M)


@pytest.mark.parametrize("scale_d,scale_t", [(3.0, 1.0), (1.0, 2.0), (0.5, 0.6)])
def test_smoothness_measures_do_not_depend_on_amplitude_or_duration(scale_d, scale_t):
    t, p, v = _reach(1e-3)
    base = _metrics(t, p, v)
    T2 = T_S * scale_t
    t2 = np.arange(0.0, T2 + 5e-4, 1e-3)
    P1 = P0 + scale_d * (P1_ - P0)
    m = _metrics(t2, min_jerk_position(t2, T2, P0, P1), min_jerk_velocity(t2, T2, P0, P1))
    for key in ("dimensionless_jerk", "ldlj", "sparc"):
        assert m[key] == pytest.approx(base[key], rel=0.01), key


P1_ = P1


def test_tremor_scores_worse_on_all_three():
    t, p, v = _reach(1e-3)
    base = _metrics(t, p, v)
    # 3 mm at 6 Hz along the reach (inside SPARC's 10 Hz band; a sideways tremor would show in the
    # speed at twice its frequency).
    direction = (P1 - P0) / np.linalg.norm(P1 - P0)
    tremor = 0.003 * np.sin(2 * np.pi * 6.0 * t)[:, None] * direction
    tremor_v = 0.003 * 2 * np.pi * 6.0 * np.cos(2 * np.pi * 6.0 * t)[:, None] * direction
    m = _metrics(t, p + tremor, v + tremor_v)
    assert m["dimensionless_jerk"] > base["dimensionless_jerk"]
    assert m["ldlj"] < base["ldlj"]
    assert m["sparc"] < base["sparc"]


def _sparc_by_direct_dft(speed, fs, fc=10.0, threshold=0.05, pad_level=4):
    """Independent SPARC: the spectrum by an explicit DFT sum, the arc length by a plain loop."""
    n = len(speed)
    nfft = int(2 ** (np.ceil(np.log2(n)) + pad_level))
    k_max = int(np.floor(fc * nfft / fs))
    k = np.arange(k_max + 1)
    spectrum = np.abs(np.exp(-2j * np.pi * np.outer(k, np.arange(n)) / nfft) @ speed)
    spectrum = spectrum / np.sum(speed)
    last = max(i for i in range(len(spectrum)) if spectrum[i] >= threshold)
    freqs = k[: last + 1] * fs / nfft
    length = 0.0
    for i in range(1, last + 1):
        length += np.hypot((freqs[i] - freqs[i - 1]) / (freqs[last] - freqs[0]), spectrum[i] - spectrum[i - 1])
    return -length


def test_sparc_matches_an_independent_computation():
    from adonis_drake.evaluation.metrics import sparc

    t, p, v = _reach(1e-3)
    speed = np.linalg.norm(v, axis=1)
    rough = speed + 0.02 * np.sin(2 * np.pi * 6 * t)
    for s in (speed, rough):
        assert sparc(s, 1000.0) == pytest.approx(_sparc_by_direct_dft(s, 1000.0), rel=1e-6)
    assert -2.0 < sparc(speed, 1000.0) < -1.2  # minimum-jerk reach: about -1.6 (Balasubramanian 2015)
