"""The via-point minimum-jerk bound (planning/minimum_jerk.py) against Flash & Hogan's closed forms:
through via points that lie on the straight minimum-jerk path at its own times, the least squared
jerk is the straight-line bound 720 D^2 / T^5, and optimising the via times finds those times."""

import math

import numpy as np
import pytest

from adonis_drake.planning.minimum_jerk import MinimumJerkPath, min_jerk_through, via_point_bound, via_point_path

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


def _derivative(path, t: float, order: int) -> np.ndarray:
    """The path's `order`-th derivative at t, from its segment's polynomial coefficients."""
    k = int(np.clip(np.searchsorted(path.times, t, side="right") - 1, 0, len(path.coefficients) - 1))
    tau = t - path.times[k]
    return sum(math.factorial(j) / math.factorial(j - order) * path.coefficients[k, j] * tau ** (j - order)
               for j in range(order, 6))


def test_the_path_through_vias_passes_them_at_rest_at_its_ends_and_is_c4():
    points = np.array([START, [0.1, 0.3, 0.0], [0.25, 0.0, -0.1], END])
    times = np.array([0.0, 0.4, 0.9, T])
    path = MinimumJerkPath(points, times)
    for p, t in zip(points, times, strict=True):
        np.testing.assert_allclose(path.value(t), p, atol=1e-12)
    for order in (1, 2):
        np.testing.assert_allclose(_derivative(path, 0.0, order), 0.0, atol=1e-9)
        np.testing.assert_allclose(_derivative(path, T, order), 0.0, atol=1e-9)
    for t in times[1:-1]:
        for order in (1, 2, 3, 4):
            np.testing.assert_allclose(_derivative(path, t - 1e-12, order), _derivative(path, t + 1e-12, order),
                                       rtol=1e-6, atol=1e-6)
    # Its squared jerk by numerical differentiation of its points.
    step = 1e-4
    x = np.array([path.value(t) for t in np.arange(0.0, T + step / 2, step)])
    assert float(np.sum((np.diff(x, 3, axis=0) / step**3) ** 2) * step) == pytest.approx(path.squared_jerk(), rel=1e-2)


def test_without_vias_the_path_is_the_closed_form_straight_move():
    path = via_point_path(START, np.zeros((0, 3)), END, T)
    for t in np.linspace(0.0, T, 9):
        np.testing.assert_allclose(path.value(t), _on_the_straight_path(t / T), atol=1e-12)
    assert path.squared_jerk() == pytest.approx(STRAIGHT, rel=1e-12)


def test_the_via_time_gradient_is_the_squared_jerks_rate_of_change():
    """The exact gradient the search over via times uses (the jump of the jerk problem's
    Hamiltonian at each via point) against central finite differences of the squared jerk, each
    via time moved alone (the points held), on a path with three vias off the straight line."""
    points = np.array([START, [0.1, 0.2, 0.0], [0.25, -0.1, 0.1], [0.2, 0.15, -0.3], END])
    times = np.array([0.0, 0.3, 0.55, 0.9, T])
    gradient = MinimumJerkPath(points, times).via_time_gradient()
    step = 1e-6
    for i in range(1, 4):
        later, earlier = times.copy(), times.copy()
        later[i] += step
        earlier[i] -= step
        rate = (min_jerk_through(points, later) - min_jerk_through(points, earlier)) / (2 * step)
        assert gradient[i - 1] == pytest.approx(rate, rel=1e-5, abs=1e-6 * abs(rate) + 1e-3)
    assert np.min(np.abs(gradient)) > 1.0  # not at a stationary point: a real test
