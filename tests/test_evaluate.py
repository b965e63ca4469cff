"""Squared jerk on the analytic minimum-jerk reach (Flash & Hogan 1985): 720 D^2 / T^5."""

import numpy as np
import pytest

from adonis_drake.evaluate import min_jerk_position, min_jerk_velocity, squared_jerk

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
