"""The via-point minimum-jerk bound (evaluation/via_bound.py) against Flash & Hogan's closed forms:
through via points that lie on the straight minimum-jerk path at its own times, the least squared
jerk is the straight-line bound 720 D^2 / T^5, and optimising the via times finds those times."""

import numpy as np
import pytest

from adonis_drake.evaluation.via_bound import min_jerk_through, via_point_bound

pytestmark = pytest.mark.oracle
START, END, T = np.zeros(3), np.array([0.3, 0.1, -0.2]), 1.3
STRAIGHT = 720.0 * float(END @ END) / T**5


def _on_the_straight_path(u: float) -> np.ndarray:
    return START + u**3 * (10 - 15 * u + 6 * u**2) * (END - START)


@pytest.mark.parametrize("fractions", [(0.3,), (0.5,), (0.2, 0.7), (0.1, 0.45, 0.9)])
def test_vias_on_the_straight_minimum_jerk_path_cost_the_straight_bound(fractions):
    vias = np.array([_on_the_straight_path(u) for u in fractions])
    times = np.array([0.0, *fractions, 1.0]) * T
    assert min_jerk_through(np.vstack([START, vias, END]), times) == pytest.approx(STRAIGHT, rel=1e-9)
    bound, found = via_point_bound(START, vias, END, T)
    assert bound == pytest.approx(STRAIGHT, rel=1e-6)
    np.testing.assert_allclose(found, fractions, atol=1e-4)


def test_without_vias_it_is_the_straight_line_bound_and_a_detour_costs_more():
    assert via_point_bound(START, np.zeros((0, 3)), END, T)[0] == pytest.approx(STRAIGHT, rel=1e-12)
    detour, _ = via_point_bound(START, np.array([[0.1, 0.3, 0.0]]), END, T)
    assert detour > STRAIGHT
    # A single via point of a 1-D move back and forth (0 -> 1 -> 0) by symmetry sits at half time.
    _, (half,) = via_point_bound(np.zeros(3), np.array([[1.0, 0, 0]]), np.zeros(3), 2.0)
    assert half == pytest.approx(0.5, abs=1e-4)
