"""An oscillating subtask as the force field runs it: not a list of points, its EPs follow the
plan's rhythm (the joint-torque controller's q_d through the IK samples), so it needs the plan's
postures (the IK plan or a posture file), not a control-point file."""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from adonis_drake.model import HANDS, NUM_DOF, Adonis, positions_from_mapping
from adonis_drake.planning.key_postures import minimum_jerk_fraction, subtask_trajectory
from adonis_drake.planning.targets import PalmTarget

# Samples a second of an oscillation's palm and elbow paths (forward kinematics of the plan's
# spline through its IK samples): a cubic spline through them is within ~0.1 mm of the paths.
RHYTHM_FK_RATE_HZ = 100.0


@dataclass(frozen=True, eq=False)
class Rhythm:
    """An oscillating subtask as the field runs it: the plan's posture q(tau) over its duration (the
    joint-torque controller's q_d through the IK samples) and, along it, the palms' and elbows'
    world positions and (orientation mode) the palms' orientations, which the field's moving EPs
    and rotational bases follow (`law.tracking_force`)."""

    duration_s: float
    q: object  # (20,) rad over tau in [0, duration_s]: a Drake trajectory (value, EvalDerivative)
    points_W: PiecewisePolynomial  # (12,) [palm right, palm left, elbow right, elbow left], m
    # (12,) [normal right, thumb right, normal left, thumb left]: the palms' orientations along it
    palm_axes_W: PiecewisePolynomial = None

    def palm_targets(self, tau: float) -> list[PalmTarget]:
        """The palms' orientations (right, left) at time tau into the subtask."""
        axes = self.palm_axes_W.value(min(max(tau, 0.0), self.duration_s)).reshape(4, 3)
        unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
        # The spline between orthonormal samples is nearly so; the thumb is made square to the normal.
        normals, thumbs = unit[0::2], unit[1::2]
        return [PalmTarget(normal_W=n, thumb_W=b - (b @ n) * n) for n, b in zip(normals, thumbs, strict=True)]

    def at(self, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """((4, 3) positions, (4, 3) velocities) of palms then elbows at time tau into the subtask."""
        tau = min(max(tau, 0.0), self.duration_s)
        return (self.points_W.value(tau).reshape(4, 3),
                self.points_W.EvalDerivative(tau, 1).reshape(4, 3) if tau < self.duration_s else np.zeros((4, 3)))

    def posture(self, tau: float) -> np.ndarray:
        """q(tau), rad (20,)."""
        return self.q.value(min(max(tau, 0.0), self.duration_s)).ravel()

    def velocity(self, tau: float) -> np.ndarray:
        """q'(tau), rad/s (20,); zero once it has ended."""
        return self.q.EvalDerivative(tau, 1).ravel() if 0.0 <= tau < self.duration_s else np.zeros(NUM_DOF)


# A reach whose palm travels less than this keeps the plan's own pace (a palm turn in place).
PALM_PACED_MIN_PATH_M = 0.02


def palm_paced(adonis: Adonis, q, duration_s: float, hand: str):
    """The path of trajectory q (over [0, duration_s]) re-timed so that `hand`'s palm covers its arc
    length at the minimum-jerk pace: one bell of palm speed, as in human reaching (the plan's own
    pace is minimum-jerk in its joint-space parameter, and a detour's palm speed has two humps). A
    C2 spline in time through samples of the re-timed path, at rest at both ends; q unchanged where
    the palm travels less than PALM_PACED_MIN_PATH_M."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    t = np.linspace(0.0, duration_s, 801)
    palms = []
    for tau in t:
        plant.SetPositions(context, q.value(tau).ravel())
        palms.append(adonis.palm_frame(hand).CalcPoseInWorld(context).translation())
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(palms, axis=0), axis=1))])
    if arc[-1] < PALM_PACED_MIN_PATH_M:
        return q
    arc = arc + 1e-12 * np.arange(len(arc))  # strictly increasing where the palm pauses
    grid = np.linspace(0.0, duration_s, max(4, math.ceil(duration_s * RHYTHM_FK_RATE_HZ)) + 1)
    wanted = arc[-1] * np.array([minimum_jerk_fraction(u) for u in grid / duration_s])
    source_times = np.interp(wanted, arc, t)
    knots = np.column_stack([q.value(tau).ravel() for tau in source_times])
    zero = np.zeros((NUM_DOF, 1))
    return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(grid, knots, zero, zero)


def make_rhythm(adonis: Adonis, q_start: np.ndarray, key, duration_s: float, pace_hand: str | None = None) -> Rhythm:
    """The Rhythm of a subtask from its key posture and the posture it starts from: an oscillation's
    samples at their times (`KeyPosture.timed`), or a reach's path through its vias (the EP
    trajectory of `ep_motion: trajectory`) at the minimum-jerk pace the joint-torque controller
    tracks, or with `pace_hand` re-timed to that palm's minimum-jerk pace (`palm_paced`)."""
    times = [0.0, *(v.fraction * duration_s for v in key.vias), duration_s]
    knots = np.column_stack([q_start, *(positions_from_mapping(v.joints_deg, degrees=True) for v in key.vias),
                             positions_from_mapping(key.joints_deg, degrees=True)])
    q = subtask_trajectory(times, knots, "spline" if key.timed else "minimum_jerk")
    if pace_hand is not None and not key.timed:
        q = palm_paced(adonis, q, duration_s, pace_hand)
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    frames = [adonis.palm_frame(h) for h in HANDS] + [plant.GetBodyByName(f"{h}_forearm").body_frame() for h in HANDS]
    grid = np.linspace(0.0, duration_s, max(4, math.ceil(duration_s * RHYTHM_FK_RATE_HZ)) + 1)
    samples, axes = [], []
    for tau in grid:
        plant.SetPositions(context, q.value(tau).ravel())
        samples.append(np.concatenate([f.CalcPoseInWorld(context).translation() for f in frames]))
        R = [frame.CalcPoseInWorld(context).rotation().matrix() for frame in frames[:2]]
        axes.append(np.concatenate([R[0][:, 2], R[0][:, 0], R[1][:, 2], R[1][:, 0]]))
    zero = np.zeros((12, 1))  # at rest where the oscillation starts and ends
    points = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(grid, np.column_stack(samples), zero, zero)
    palm_axes = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(grid, np.column_stack(axes), zero, zero)
    return Rhythm(duration_s=duration_s, q=q, points_W=points, palm_axes_W=palm_axes)


