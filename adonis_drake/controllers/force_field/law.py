"""The convergent force field of paper Section 5 as plain functions: the ones the system calls.

Each control point x_i defines a basis field on the hand that reaches it,

    F_i(x, v) = c (v_des_i(x - x_i) - v),      v_des_i(e) = -(e / |e|) g_i(|e|),

with c the field gain (N s/m). The paper writes c (v_actual - v_desired); with c > 0 that field
pushes the hand away, so the sign is flipped here to the one that converges. The desired speed
g_i(d) makes a reach from rest a bell: over a basis' nominal reach (distance D_i, the hand's
distance from x_i when the basis is switched on, and duration T) it is the minimum-jerk speed at
the same remaining fraction of the distance,

    g_i(d) = min(k_final d, (D_i / T) max(b_floor, 30 tau^2 (1 - tau)^2)),
    with tau solving 1 - d / D_i = 10 tau^3 - 15 tau^4 + 6 tau^5,

where the floor b_floor lets a hand at rest start, and the linear part k_final d makes the EP a
stable, smooth end point. Two bases acting together are combined by vector summation with weights
(1 - w, w) (the paper's choice; their EP is then the weighted mean) or, as an option, the basis of
larger weight alone (winner-take-all).

The rotational basis (orientation mode) turns the palm frame P the same way: a torque

    tau_i(R_WP, w) = c_r (w_des_i - w),      w_des_i = a g_i(theta),

with (a, theta) the axis (world) and angle of the rotation that takes the palm to its target,
and g_i the same bell over the turn's angle Theta_i (the angle when the basis is switched on)
and its own reach time and final gain. A target is a palm normal, optionally with the thumb
direction; without a thumb the palm turns by the smallest rotation that lays its normal on the
target's, and a half turn (normal opposite to the target) goes about the hand's long axis, the
palm frame's y (the forearm's pronation and supination, as a dancer turns the palm over).
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RotationMatrix

from adonis_drake.planning.targets import PalmTarget, palm_frame_toward

# Peak of the minimum-jerk speed shape 30 tau^2 (1 - tau)^2 (at tau = 1/2).
MIN_JERK_PEAK = 1.875
COMBINATIONS = ("vector_sum", "winner_take_all")


def bell_table(n: int = 401) -> np.ndarray:
    """The minimum-jerk speed shape 30 tau^2 (1 - tau)^2 tabulated at n remaining fractions rho in
    [0, 1] (tau from inverting the minimum-jerk progress 10 tau^3 - 15 tau^4 + 6 tau^5 = 1 - rho)."""
    tau = np.linspace(0.0, 1.0, 20001)
    progress = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    tau_at = np.interp(1.0 - np.linspace(0.0, 1.0, n), progress, tau)
    return 30 * tau_at**2 * (1 - tau_at) ** 2


@dataclass(frozen=True, eq=False)
class BellLaw:
    """The constants of a basis (SI units): a position field's (gain c in N s/m, distances in m) or
    a rotational one's (gain c_r in N m s/rad, angles in rad)."""

    gain: float  # c or c_r
    reach_time_s: float  # T
    bell_floor: float  # b_floor, as a fraction of the bell's peak
    final_gain_per_s: float  # k_final, 1/s
    combination: str = "vector_sum"  # or "winner_take_all"
    bell: np.ndarray = None  # the bell_table(); computed when not given

    def __post_init__(self):
        if self.bell is None:
            object.__setattr__(self, "bell", bell_table())


def desired_speed(d: float, D: float, law: BellLaw) -> float:
    """g(d): the desired palm speed (m/s, or rad/s for a turn) at distance d from the EP of a basis
    switched on at distance D (or angle d of a turn that started D away)."""
    linear = law.final_gain_per_s * d
    if D <= 1e-9:
        return linear
    x = min(d / D, 1.0) * (len(law.bell) - 1)  # linear interpolation in the table
    i = min(int(x), len(law.bell) - 2)
    shape = float(law.bell[i] + (law.bell[i + 1] - law.bell[i]) * (x - i))
    shape = max(shape, law.bell_floor * MIN_JERK_PEAK)
    return min(linear, D / law.reach_time_s * shape)


def basis_force(p_WP: np.ndarray, v_WP: np.ndarray, p_WE: np.ndarray, D: float, law: BellLaw) -> np.ndarray:
    """F = c (v_des(p - ep) - v) of one basis with EP p_WE on a palm at p_WP moving at v_WP (world, N)."""
    e = np.asarray(p_WP, dtype=float) - p_WE
    d = math.sqrt(float(e @ e))
    v_des = -e * (desired_speed(d, D, law) / d) if d > 1e-12 else np.zeros(3)
    return law.gain * (v_des - v_WP)


def tracking_force(p_WP: np.ndarray, v_WP: np.ndarray, p_WE: np.ndarray, v_WE: np.ndarray, law: BellLaw) -> np.ndarray:
    """F = c (v_E + k (ep - p) - v) of a basis whose EP moves (p_WE at v_WE: an oscillating EP): the
    hold basis (k the final gain) carried along with its EP's velocity, so that it follows the EP
    without the lag a fixed-EP field would have (world, N)."""
    return law.gain * (np.asarray(v_WE) + law.final_gain_per_s * (np.asarray(p_WE) - p_WP) - v_WP)


def combine(a_prev: np.ndarray, a_cur: np.ndarray, w: float, combination: str) -> np.ndarray:
    """Two bases' outputs (forces, torques or EPs) with weights (1 - w, w): their vector sum, or
    the winner's alone."""
    if combination == "vector_sum":
        return (1.0 - w) * a_prev + w * a_cur
    return a_cur if w >= 0.5 else a_prev


@dataclass(frozen=True, eq=False)
class Pull:
    """One basis on a hand (its palm's position, its elbow's, or its palm's orientation): its target
    (an EP, world frame, m; or a PalmTarget), its size D (the distance or angle when it was switched
    on; 0: the linear hold), and the basis it replaced, blended out after a switch (None: none)."""

    target: object
    size: float = 0.0
    previous: object = None
    previous_size: float = 0.0


def blended(basis, pull: Pull, w: float, combination: str):
    """basis(target, size) of a pull: its own alone once its weight w is 1 (or when it replaced
    none), else the replaced basis' and its own combined with weights (1 - w, w)."""
    current = basis(pull.target, pull.size)
    if pull.previous is None or w >= 1.0:
        return current
    return combine(basis(pull.previous, pull.previous_size), current, w, combination)


def pull_force(p_W: np.ndarray, v_W: np.ndarray, pull: Pull, w: float, law: BellLaw) -> np.ndarray:
    """The force of a pull on a point at p_W moving at v_W (world, N)."""
    return blended(lambda ep, D: basis_force(p_W, v_W, ep, D, law), pull, w, law.combination)


def pull_ep(pull: Pull, w: float, combination: str) -> np.ndarray:
    """The EP of a pull: its own, or during a hand-over the two bases' EPs combined."""
    return blended(lambda ep, _: np.asarray(ep, dtype=float), pull, w, combination)


def pull_torque(R_WP: np.ndarray, w_WP: np.ndarray, pull: Pull, w: float, law: BellLaw) -> np.ndarray:
    """The torque of a rotational pull on a palm at R_WP turning at w_WP (world, N m)."""
    return blended(lambda target, Theta: basis_torque(R_WP, w_WP, target, Theta, law), pull, w, law.combination)


def smoothstep(x: float) -> float:
    """3 x^2 - 2 x^3 on [0, 1], clamped: a hand-over that starts and ends with zero rate."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


def turn_to(R_WP: np.ndarray, normal_W: np.ndarray, thumb_W: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """(axis a, world frame, unit; angle theta in [0, pi], rad) of the rotation that takes the palm
    frame R_WP (3x3, +z the palm normal, +x the thumb side) to its target: the normal `normal_W`
    and, if given, the thumb toward `thumb_W` (its part normal to the target normal)."""
    R_WP = np.asarray(R_WP, dtype=float)
    if thumb_W is not None:
        return rotation_to(R_WP, palm_frame_toward(normal_W, thumb_W))
    n_star = np.asarray(normal_W, dtype=float) / np.linalg.norm(normal_W)
    n = R_WP[:, 2]
    cross = np.cross(n, n_star)
    sin, cos = float(np.linalg.norm(cross)), float(n @ n_star)
    if sin > 1e-9:
        return cross / sin, math.atan2(sin, cos)
    if cos > 0:
        return R_WP[:, 1].copy(), 0.0
    return R_WP[:, 1].copy(), math.pi  # a half turn: about the hand's long axis


def rotation_to(R_WP: np.ndarray, R_W_target: np.ndarray) -> tuple[np.ndarray, float]:
    """(axis, world frame; angle in [0, pi]) of the rotation that takes the frame R_WP to R_W_target."""
    aa = RotationMatrix(R_W_target @ R_WP.T).ToAngleAxis()
    return np.asarray(aa.axis()), float(aa.angle())


def turn_to_target(R_WP: np.ndarray, target: PalmTarget) -> tuple[np.ndarray, float]:
    """`turn_to` for a PalmTarget, using its precomputed frame when it has a thumb."""
    if target.R_W is not None:
        return rotation_to(R_WP, target.R_W)
    return turn_to(R_WP, target.normal_W)


def turn_torque(w_WP: np.ndarray, axis_W: np.ndarray, angle: float, Theta: float, law: BellLaw) -> np.ndarray:
    """tau = c_r (a g(theta) - w) of one rotational basis on a palm turning at w_WP (world, N m)."""
    return law.gain * (np.asarray(axis_W) * desired_speed(angle, Theta, law) - np.asarray(w_WP))


def basis_torque(R_WP: np.ndarray, w_WP: np.ndarray, target: PalmTarget, Theta: float, law: BellLaw) -> np.ndarray:
    """tau = c_r (a g(theta) - w) of one rotational basis toward `target` on a palm at R_WP
    turning at w_WP (world, N m); Theta: the turn's angle when the basis was switched on."""
    axis, angle = turn_to_target(R_WP, target)
    return turn_torque(w_WP, axis, angle, Theta, law)
