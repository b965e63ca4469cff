"""The minimum-jerk bound through a movement's own via points (Flash & Hogan 1985).

The straight-line bound 720 D^2 / T^5 is the least squared jerk of any move of duration T between
two points at rest. A movement that must pass intermediate points (a plan's via postures, the
force field's control points) cannot reach it; its fair reference is the least squared jerk of a
move through those points in order, at rest at both ends. For given passage times that move is a
quintic spline continuous up to its fourth derivative at every via point (the Euler-Lagrange
condition x^(6) = 0 with interior point constraints); its squared jerk is a quadratic in the
spline's coefficients, integrated exactly here. The passage times are then chosen to minimise it
(Flash & Hogan's "optimised via times"), by scipy's bounded quasi-Newton search over the segment
durations' shares of T, with the exact gradient: along each segment of such a spline
H = |x'''|^2 - 2 x''.x'''' + 2 x'.x^(5) is constant (the jerk problem's Hamiltonian), and moving a
via point's passage time changes the squared jerk at the rate of H's jump there, H after minus H
before (a test checks it against finite differences).
"""

import math

import numpy as np

# The squared jerk of a*t^3-type terms integrates exactly: with x''' = 6 c3 + 24 c4 t + 60 c5 t^2,
# int_0^h (x''')^2 dt = c^T Q(h) c over (c3, c4, c5).


def _jerk_gram(h: float) -> np.ndarray:
    """Q(h): int_0^h (6 c3 + 24 c4 t + 60 c5 t^2)^2 dt = [c3 c4 c5] Q [c3 c4 c5]^T."""
    a = np.array([6.0, 24.0, 60.0])
    powers = np.array([[0, 1, 2], [1, 2, 3], [2, 3, 4]])
    return np.outer(a, a) * h ** (powers + 1) / (powers + 1)


class MinimumJerkPath:
    """The minimum-jerk path through `points` (n+1, d) at `times` (n+1,), at rest (zero velocity and
    acceleration) at the first and last: a quintic spline continuous up to its fourth derivative at
    every interior point (module docstring)."""

    def __init__(self, points: np.ndarray, times: np.ndarray):
        points, self.times = np.asarray(points, dtype=float), np.asarray(times, dtype=float)
        n = len(points) - 1
        h = np.diff(self.times)
        A = np.zeros((6 * n, 6 * n))
        b = np.zeros((6 * n, points.shape[1]))
        row = 0

        def derivative_row(k: int, tau: float, order: int) -> np.ndarray:
            r = np.zeros(6 * n)
            for j in range(order, 6):
                r[6 * k + j] = math.factorial(j) / math.factorial(j - order) * tau ** (j - order)
            return r
        for k in range(n):  # each segment starts and ends at its points
            A[row], b[row] = derivative_row(k, 0.0, 0), points[k]
            A[row + 1], b[row + 1] = derivative_row(k, h[k], 0), points[k + 1]
            row += 2
        for order in (1, 2):  # at rest at both ends
            A[row] = derivative_row(0, 0.0, order)
            A[row + 1] = derivative_row(n - 1, h[-1], order)
            row += 2
        for k in range(1, n):  # continuous up to the fourth derivative at every via point
            for order in (1, 2, 3, 4):
                A[row] = derivative_row(k - 1, h[k - 1], order) - derivative_row(k, 0.0, order)
                row += 1
        # Segment k is sum_j coefficients[k, j] (t - times[k])^j.
        self.coefficients = np.linalg.solve(A, b).reshape(n, 6, -1)

    def value(self, t: float) -> np.ndarray:
        """The point at time t (clamped to the path's times)."""
        t = min(max(float(t), self.times[0]), self.times[-1])
        k = int(np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.coefficients) - 1))
        tau = t - self.times[k]
        return sum(self.coefficients[k, j] * tau ** j for j in range(6))

    def via_time_gradient(self) -> np.ndarray:
        """d(squared jerk)/d(passage time) at each interior point (n-1,), the via points held: the
        jump of H there (module docstring), each segment's H from its coefficients at its start."""
        c = self.coefficients
        H = (36 * np.einsum("kd,kd->k", c[:, 3], c[:, 3]) - 96 * np.einsum("kd,kd->k", c[:, 2], c[:, 4])
             + 240 * np.einsum("kd,kd->k", c[:, 1], c[:, 5]))
        return H[1:] - H[:-1]

    def squared_jerk(self) -> float:
        """int |x'''|^2 dt over the path, exactly."""
        return sum(float(np.einsum("id,ij,jd->", c[3:], _jerk_gram(h), c[3:]))
                   for c, h in zip(self.coefficients, np.diff(self.times), strict=True))


def min_jerk_through(points: np.ndarray, times: np.ndarray) -> float:
    """Squared jerk (m^2/s^5) of the minimum-jerk path through `points` (n+1, 3) at `times` (n+1,),
    at rest (zero velocity and acceleration) at the first and last."""
    return MinimumJerkPath(points, times).squared_jerk()


def via_point_bound(start: np.ndarray, vias: np.ndarray, end: np.ndarray,
                    duration_s: float) -> tuple[float, np.ndarray]:
    """(least squared jerk, m^2/s^5, of a move of `duration_s` from `start` through `vias` (k, 3) in
    order to `end`, at rest at both ends, over the via times; those times as fractions of the
    duration). Without vias it is the straight-line bound 720 D^2 / T^5."""
    # scipy.optimize is imported here, not at the top: it costs ~0.35 s, and a run's start-up
    # (which imports this module through the planners) never calls it.
    from scipy.optimize import minimize

    points = np.vstack([start, np.reshape(vias, (-1, 3)), end])
    if len(points) == 2:
        return 720.0 * float(np.sum((end - start) ** 2)) / duration_s ** 5, np.array([])
    lengths = np.maximum(np.linalg.norm(np.diff(points, axis=0), axis=1), 1e-6)

    def cost(z: np.ndarray) -> tuple[float, np.ndarray]:
        """The squared jerk at the via times that the shares' logarithms z give, and its gradient in z."""
        shares = np.exp(z - z.max())
        shares /= shares.sum()
        path = MinimumJerkPath(points, np.concatenate([[0.0], np.cumsum(shares)]) * duration_s)
        # Via time i is T times the sum of the shares before it: d/d(share k) is T times the sum of
        # the gradient over the via times after segment k.
        by_share = duration_s * np.append(np.cumsum(path.via_time_gradient()[::-1])[::-1], 0.0)
        return path.squared_jerk(), shares * (by_share - shares @ by_share)
    # Start from times in proportion to the segments' lengths; the shares' logarithms are free.
    z0 = np.log(lengths / lengths.sum())
    best = minimize(cost, z0, jac=True, method="L-BFGS-B")
    z = best.x if best.fun < cost(z0)[0] else z0
    shares = np.exp(z - z.max())
    return float(cost(z)[0]), np.cumsum(shares / shares.sum())[:-1]


def via_point_path(start: np.ndarray, vias: np.ndarray, end: np.ndarray, duration_s: float) -> MinimumJerkPath:
    """The move of `via_point_bound`: from `start` through `vias` to `end` over [0, duration_s] at
    the optimised via times; its squared jerk is the bound."""
    _, fractions = via_point_bound(start, vias, end, duration_s)
    points = np.vstack([start, np.reshape(vias, (-1, 3)), end])
    return MinimumJerkPath(points, np.concatenate([[0.0], fractions, [1.0]]) * duration_s)
