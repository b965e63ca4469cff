"""Where a goal is in the world at a posture, by Drake's forward kinematics; a palm orientation to turn to."""

import math
from dataclasses import dataclass

import numpy as np

from adonis_drake.model import Adonis
from adonis_drake.tasks import Goal
from adonis_drake.tasks.schema import GAZE_PALMS, Gaze


def cartesian_target_W(adonis: Adonis, q: np.ndarray, goal: Goal) -> np.ndarray:
    """p_WG: the world position of a Cartesian goal (landmark + torso-frame offset) at posture q."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    X_WT = adonis.torso_frame().CalcPoseInWorld(context)
    p_TL = adonis.landmark_frame(goal.landmark).CalcPose(context, adonis.torso_frame()).translation()
    return X_WT.multiply(p_TL + np.asarray(goal.offset_T_m, dtype=float))


def palm_normal_angle_deg(adonis: Adonis, q: np.ndarray, hand: str, direction: str) -> float:
    """Angle between the palm normal and world down (-z) or up (+z), degrees."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    n_W = adonis.palm_frame(hand).CalcPoseInWorld(context).rotation().matrix()[:, 2]
    target = np.array([0.0, 0.0, -1.0 if direction == "down" else 1.0])
    return math.degrees(math.acos(float(np.clip(n_W @ target, -1.0, 1.0))))


def palm_normal_angle_T_deg(adonis: Adonis, q: np.ndarray, hand: str, normal_T) -> float:
    """Angle between the palm normal and a direction given in the torso frame, degrees."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    n_W = adonis.palm_frame(hand).CalcPoseInWorld(context).rotation().matrix()[:, 2]
    target = adonis.torso_frame().CalcPoseInWorld(context).rotation().matrix() @ np.asarray(normal_T, dtype=float)
    return math.degrees(math.acos(float(np.clip(n_W @ target / np.linalg.norm(target), -1.0, 1.0))))


def palm_normal_error_deg(adonis: Adonis, q: np.ndarray, hand: str, goal: Goal) -> float:
    """How far the palm normal is from the one a goal names (a word or a torso-frame vector), deg;
    NaN where it names none."""
    if goal.palm_normal:
        return palm_normal_angle_deg(adonis, q, hand, goal.palm_normal)
    if goal.palm_normal_T:
        return palm_normal_angle_T_deg(adonis, q, hand, goal.palm_normal_T)
    return float("nan")


def gaze_error_deg(adonis: Adonis, q: np.ndarray, gaze: Gaze | None) -> float:
    """The angle between where the eyes look (the `eyes` frame's +x) and the gaze's target (a palm,
    or a landmark plus a torso-frame offset) at posture q, deg; NaN without a gaze."""
    if gaze is None:
        return float("nan")
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    if gaze.at in GAZE_PALMS:
        p_WT = adonis.palm_frame(gaze.at.removesuffix("_palm")).CalcPoseInWorld(context).translation()
    else:
        p_WT = cartesian_target_W(adonis, q, Goal(kind="cartesian", landmark=gaze.at, offset_T_m=gaze.offset_T_m))
    X_WE = plant.GetFrameByName("eyes").CalcPoseInWorld(context)
    to_target = p_WT - X_WE.translation()
    look = X_WE.rotation().matrix()[:, 0]
    return math.degrees(math.acos(float(np.clip(look @ to_target / np.linalg.norm(to_target), -1.0, 1.0))))


def palm_frame_toward(normal_W: np.ndarray, thumb_W: np.ndarray) -> np.ndarray:
    """R_WP of the palm frame with +z along `normal_W` and +x along the part of `thumb_W` normal to it."""
    n_star = np.asarray(normal_W, dtype=float) / np.linalg.norm(normal_W)
    x = np.asarray(thumb_W, dtype=float) - (np.asarray(thumb_W, dtype=float) @ n_star) * n_star
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(n_star, x), n_star])


@dataclass(frozen=True, eq=False)
class PalmTarget:
    """A palm orientation to turn to (world frame): the palm normal and, optionally, the thumb's
    direction (its part normal to the palm normal counts)."""

    normal_W: np.ndarray  # (3,) unit
    thumb_W: np.ndarray | None = None  # (3,) or None: the smallest turn that lays the normal on target
    R_W: np.ndarray = None  # with a thumb, the target palm frame (computed once, not at every update)

    def __post_init__(self):
        if self.thumb_W is not None and self.R_W is None:
            object.__setattr__(self, "R_W", palm_frame_toward(self.normal_W, self.thumb_W))
