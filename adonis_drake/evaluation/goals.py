"""Whether each subtask reached its goal, and how close any two bodies not joined by a joint came.

These need the model (forward kinematics, collision geometry), so they sit beside the pure
evaluator: they turn logged joint positions into numbers the evaluator tabulates.
"""

import math
from dataclasses import dataclass

import numpy as np

from adonis_drake.model import JOINT_NAMES, Adonis, make_adonis_diagram
from adonis_drake.planning.targets import cartesian_target_W, palm_normal_angle_deg, palm_normal_error_deg
from adonis_drake.tasks import Goal, Subtask

# Reach tolerances of the joint-torque controller's goals: joint-space goals within 5 deg with
# the palm normal within 15 deg of down/up; Cartesian goals within 5 cm (and the palm normal within
# 15 deg of the one a Reach names).
JOINT_TOLERANCE_DEG = 5.0
PALM_NORMAL_TOLERANCE_DEG = 15.0
CARTESIAN_TOLERANCE_M = 0.05


@dataclass
class GoalResult:
    """How the end of one subtask compares with its goal."""

    reached: bool
    goal_error: float  # m for Cartesian goals, degrees (largest joint error) for joint goals
    palm_normal_error_deg: float  # angle from the required palm direction (NaN if none required)


def check_goal(adonis: Adonis, subtask: Subtask, q_end: np.ndarray, *,
               cartesian_tolerance_m: float = CARTESIAN_TOLERANCE_M, hand: str | None = None,
               goal: Goal | None = None) -> GoalResult:
    """Compares the posture at the end of a subtask with its goal (or with `goal` of `hand`, e.g.
    the other hand's in a two-hand subtask)."""
    goal = subtask.goal if goal is None else goal
    hand = subtask.hand if hand is None else hand
    if goal.kind == "joint_posture":
        errors = [abs(math.degrees(q_end[JOINT_NAMES.index(n)]) - a) for n, a in goal.joints_deg.items()]
        error = max(errors, default=0.0)  # none named: an oscillation about where its step began
        normal_error = (palm_normal_angle_deg(adonis, q_end, hand, goal.palm_normal)
                        if goal.palm_normal else float("nan"))
        reached = error <= JOINT_TOLERANCE_DEG and (not goal.palm_normal or normal_error <= PALM_NORMAL_TOLERANCE_DEG)
        return GoalResult(reached=bool(reached), goal_error=float(error), palm_normal_error_deg=float(normal_error))
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q_end)
    p_WP = adonis.palm_frame(hand).CalcPoseInWorld(context).translation()
    error = float(np.linalg.norm(p_WP - cartesian_target_W(adonis, q_end, goal)))
    normal_error = palm_normal_error_deg(adonis, q_end, hand, goal)
    reached = error <= cartesian_tolerance_m and not normal_error > PALM_NORMAL_TOLERANCE_DEG  # (NaN: none named)
    return GoalResult(reached=bool(reached), goal_error=error, palm_normal_error_deg=normal_error)


# Pairs farther apart than this are not looked at: some pair of a posture is always closer (a
# hanging forearm is 0.5 cm from the hip), and the broad phase skips the rest.
CLEARANCE_HORIZON_M = 0.25


class ClearanceMeter:
    """Minimum signed distance over every pair of bodies not joined by a joint (arm-arm, hand-hand,
    hand-hip, arm-torso, arm-head, ...), per posture, by SceneGraph on the model's collision shapes;
    the model's collision filters exclude exactly the pairs joined by a joint."""

    def __init__(self):
        self.diagram, self.adonis = make_adonis_diagram()
        self.context = self.diagram.CreateDefaultContext()
        self._plant_context = self.adonis.plant.GetMyMutableContextFromRoot(self.context)
        self._sg_context = self.adonis.scene_graph.GetMyContextFromRoot(self.context)
        self._inspector = self.adonis.scene_graph.model_inspector()

    def _name(self, geometry_id) -> str:
        return self._inspector.GetName(geometry_id).removeprefix("adonis::")

    def _bodies(self, geometry_ids) -> frozenset[str]:
        plant = self.adonis.plant
        return frozenset(plant.GetBodyFromFrameId(self._inspector.GetFrameId(g)).name() for g in geometry_ids)

    def clearance(self, q: np.ndarray, exempt: frozenset[frozenset[str]] = frozenset()) -> tuple[float, str]:
        """(distance m, 'a vs b') of the closest pair at posture q (the horizon if none is nearer),
        leaving out the pairs of bodies in `exempt` (touches asked for: {hand body, touched body})."""
        self.adonis.plant.SetPositions(self._plant_context, q)
        query = self.adonis.scene_graph.get_query_output_port().Eval(self._sg_context)
        best, closest = CLEARANCE_HORIZON_M, None
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(CLEARANCE_HORIZON_M):
            if pair.distance < best and not (exempt and self._bodies((pair.id_A, pair.id_B)) in exempt):
                best, closest = pair.distance, pair
        # Only the closest pair is named: a posture has dozens of pairs within the horizon.
        return best, "" if closest is None else f"{self._name(closest.id_A)} vs {self._name(closest.id_B)}"

    def clearances(self, q: np.ndarray, stride: int = 1, exempt_rows=()) -> np.ndarray:
        """Clearance for every `stride`-th row of q (N, 20); rows in between repeat the last value.
        `exempt_rows`: (i0, i1, bodies) where the pair of `bodies` is left out over rows [i0, i1)."""
        out = np.empty(len(q))
        for k in range(0, len(q), stride):
            out[k:k + stride] = self.clearance(q[k], exempt_at(exempt_rows, k))[0]
        return out


def exempt_at(exempt_rows, k: int) -> frozenset[frozenset[str]]:
    """The body pairs left out of the clearance at row k (`ClearanceMeter.clearances`)."""
    return frozenset(bodies for i0, i1, bodies in exempt_rows if i0 <= k < i1)
