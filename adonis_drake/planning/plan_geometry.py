"""The plan's geometry on one diagram (plant + SceneGraph) of the model: where a goal's palm target
is and which way it faces, clearances, and the checks every planned path must pass.

A path of the moving arms (a subtask's spline, or an optimiser's path) is sound where, all along it,
those arms keep `path_clearance_m` from everything (or 1 mm less than an end that has less) and
every joint stays `LIMIT_SLACK_DEG` inside its limits: the body only, no controller's term. The IK
plan (`ik_postures`), its collision-free detours (`collision_free_paths`) and the joint torque's palm
paths (`cartesian_paths`) all judge by `flaw`. A touch the dance asks for (`Touch`) lets its pair
meet near the contact point, no deeper than the press (`TOUCH_PRESS_M`); the planner sets the
touches in force while it plans each step (`touches`).
"""

import math
import pathlib
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

from adonis_drake.model import ARM_JOINTS, JOINT_NAMES, make_adonis_diagram
from adonis_drake.planning.key_postures import subtask_trajectory
from adonis_drake.tasks import Goal, Task

PALM_TOLERANCE_M = 0.003
PALM_NORMAL_TOLERANCE_DEG = 20.0
# A palm normal the dance names (a Reach's palm_normal_T) is judged within 15 deg: planned within 10.
NAMED_PALM_NORMAL_TOLERANCE_DEG = 10.0
MIN_DISTANCE_M = 0.01
WRIST_FLEXION_MAX_DEG = 35.0
LIMIT_MARGIN_DEG = 5.0
PATH_CLEARANCE_M = 0.005  # a spline closer than this somewhere gets via postures
VIA_CLEARANCE_M = 0.03  # room a via posture keeps: the arm passes it at speed
LIMIT_SLACK_DEG = 2.0  # how close to a joint limit a spline may come between its knots
PATH_SAMPLES = 25  # minimum-distance constraints along an optimised path (the check samples 4x as many)
# A touch (a goal's `touch`): the hand's nearest part lies TOUCH_PRESS_M (within 1 mm) into the
# touched surface, so that the controllers press it there lightly, with the palm centre within
# TOUCH_PALM_TOLERANCE_M of the contact point (the palm or the fingers touch: the forearm, thicker
# than the hand, keeps the palm from lying flat on a flat surface). The pair may meet, no deeper than
# the press and 1 mm, while the palm is within TOUCH_ZONE_M of the contact point (the last few
# centimetres of the way in and the first of the way out), and keeps the clearance of every pair
# elsewhere (a path is judged with 1 mm more room than the posture's bound). The dance's target must
# be within TOUCH_REACH_M of the touched body's surface.
TOUCH_PRESS_M = 0.005
TOUCH_PALM_TOLERANCE_M = 0.03
TOUCH_ZONE_M = 0.04
TOUCH_APPROACH_M = 0.02  # the ways in and out: the palm's last and first 2 cm, along the surface's normal
TOUCH_REACH_M = 0.03


@dataclass(frozen=True, eq=False)
class Touch:
    """A palm touching a body: the pair (the hand, `body`) may meet near the contact point."""

    hand: str
    body: str
    p_T: np.ndarray  # the contact point on the touched surface, torso frame, m
    n_T: np.ndarray  # the unit outward normal there (the palm faces -n_T), torso frame
    geometry: object = None  # the touched body's collision shape nearest the target (a GeometryId)


@dataclass(frozen=True)
class Settings:
    """What the planner's result depends on besides the dance and the model (a cache-key input)."""

    palm_tolerance_m: float = PALM_TOLERANCE_M
    palm_normal_tolerance_deg: float = PALM_NORMAL_TOLERANCE_DEG
    named_palm_normal_tolerance_deg: float = NAMED_PALM_NORMAL_TOLERANCE_DEG
    min_distance_m: float = MIN_DISTANCE_M
    path_clearance_m: float = PATH_CLEARANCE_M
    via_clearance_m: float = VIA_CLEARANCE_M


class PlanGeometry:
    """Goal targets, clearances and path checks at postures of the model, on one diagram of its own."""

    def __init__(self, task: Task, settings: Settings = Settings(), *, dance_path: pathlib.Path | str | None = None):
        self.task, self.settings, self.dance_path = task, settings, dance_path
        self.diagram, self.adonis = make_adonis_diagram()
        self.plant = self.adonis.plant
        self.lower = self.adonis.position_lower_limits() + math.radians(LIMIT_MARGIN_DEG)
        self.upper = self.adonis.position_upper_limits() - math.radians(LIMIT_MARGIN_DEG)
        self._context = self.diagram.CreateDefaultContext()
        self._plant_context = self.plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = self.adonis.scene_graph.GetMyContextFromRoot(self._context)
        self._segment_contexts: dict[tuple[str, ...], object] = {}
        self._spline_limits = (self.adonis.position_lower_limits() + math.radians(LIMIT_SLACK_DEG),
                               self.adonis.position_upper_limits() - math.radians(LIMIT_SLACK_DEG))
        # The touches in force while a step is planned (set by the planner): their pairs may meet
        # near their contact points (`clearance`).
        self.touches: tuple[Touch, ...] = ()

    def target_T(self, q: np.ndarray, goal: Goal) -> np.ndarray:
        """p_TG: the palm target of a Cartesian goal in the torso frame at posture q."""
        self.plant.SetPositions(self._plant_context, q)
        p_TL = self.adonis.landmark_frame(goal.landmark).CalcPose(self._plant_context, self.adonis.torso_frame())
        return p_TL.translation() + np.asarray(goal.offset_T_m, dtype=float)

    def surface_normal_T(self, q: np.ndarray, goal: Goal, p_TG: np.ndarray) -> np.ndarray:
        """Outward normal of the goal body's surface nearest the target, torso frame (SceneGraph's
        signed-distance gradient); the offset's direction if the body has no collision shape. A goal
        that names the palm normal (`palm_normal_T`) gets its opposite: the palm faces that way."""
        if goal.palm_normal_T:
            n = np.asarray(goal.palm_normal_T, dtype=float)
            return -n / np.linalg.norm(n)
        self.plant.SetPositions(self._plant_context, q)
        X_WT = self.adonis.torso_frame().CalcPoseInWorld(self._plant_context)
        body = self.adonis.landmark_frame(goal.landmark).body()
        ids = set(self.plant.GetCollisionGeometriesForBody(body))
        query = self.adonis.scene_graph.get_query_output_port().Eval(self._sg_context)
        best = None
        for d in query.ComputeSignedDistanceToPoint(X_WT.multiply(p_TG), 1.0):
            if d.id_G in ids and (best is None or d.distance < best.distance):
                best = d
        if best is None:
            offset = np.asarray(goal.offset_T_m, dtype=float)
            return offset / np.linalg.norm(offset)
        return X_WT.rotation().inverse().multiply(np.asarray(best.grad_W).ravel())

    def palm_targets(self, q: np.ndarray, goals: dict[str, Goal]) -> dict[str, tuple[np.ndarray, np.ndarray, float]]:
        """hand -> (p_TG, inward n_T, its tolerance in degrees) of each Cartesian goal at posture q: a
        normal the dance names (palm_normal_T) is held to `named_palm_normal_tolerance_deg`, the
        body's surface normal to `palm_normal_tolerance_deg`."""
        out = {}
        for hand, goal in goals.items():
            p_TG = self.target_T(q, goal)
            tolerance = (self.settings.named_palm_normal_tolerance_deg if goal.palm_normal_T
                         else self.settings.palm_normal_tolerance_deg)
            if goal.touch:  # the contact point on the touched surface (the IK presses the hand into it)
                touch, n_T = self.touch_of(q, hand, goal)
                out[hand] = (touch.p_T, n_T, tolerance)
            else:
                out[hand] = (p_TG, self.surface_normal_T(q, goal, p_TG), tolerance)
        return out

    def touch_of(self, q: np.ndarray, hand: str, goal: Goal) -> tuple[Touch, np.ndarray]:
        """(the Touch, the unit n_T the palm faces against) of a touching goal at posture q: on a body,
        the point of its surface nearest the dance's target (on its nearest shape), n_T its outward
        normal there; on the other hand, which moves too, the target itself and the palm's named way
        (n_T = -palm_normal_T).
        ValueError if the target is more than TOUCH_REACH_M from the touched body's surface."""
        p_TG = self.target_T(q, goal)
        if goal.touch.endswith("_hand"):
            n = np.asarray(goal.palm_normal_T, dtype=float)
            shape = self.plant.GetCollisionGeometriesForBody(self.plant.GetBodyByName(goal.touch))[0]
            n_T = -n / np.linalg.norm(n)
            return Touch(hand, goal.touch, p_TG, n_T, shape), n_T
        self.plant.SetPositions(self._plant_context, q)
        X_WT = self.adonis.torso_frame().CalcPoseInWorld(self._plant_context)
        ids = set(self.plant.GetCollisionGeometriesForBody(self.plant.GetBodyByName(goal.touch)))
        query = self.adonis.scene_graph.get_query_output_port().Eval(self._sg_context)
        nearest = min((d for d in query.ComputeSignedDistanceToPoint(X_WT.multiply(p_TG), 1.0) if d.id_G in ids),
                      key=lambda d: d.distance)
        if abs(nearest.distance) > TOUCH_REACH_M:
            raise ValueError(f"the target is {abs(nearest.distance) * 100:.1f} cm from the {goal.touch}'s surface "
                             f"(a touch's target must be within {TOUCH_REACH_M * 100:g} cm of it)")
        n_T = X_WT.rotation().inverse().multiply(np.asarray(nearest.grad_W).ravel())
        n_T = n_T / np.linalg.norm(n_T)
        return Touch(hand, goal.touch, p_TG - nearest.distance * n_T, n_T, nearest.id_G), n_T

    def palm_direction_error_deg(self, q: np.ndarray, hand: str, n_T: np.ndarray) -> float:
        """The angle (deg) between the palm's normal at q and the way it should face, -n_T (torso frame)."""
        self.plant.SetPositions(self._plant_context, q)
        X_TP = self.adonis.palm_frame(hand).CalcPose(self._plant_context, self.adonis.torso_frame())
        normal_T = X_TP.rotation().col(2)
        cos = float(-np.asarray(n_T) @ normal_T / np.linalg.norm(n_T))
        return math.degrees(math.acos(min(max(cos, -1.0), 1.0)))

    def clearance(self, q: np.ndarray, moving: tuple[str, ...] | None = None) -> float:
        """Smallest signed distance over every pair of bodies not joined by a joint, m; with `moving`
        (hands), only the pairs with a body of those arms (the others keep their distance)."""
        pairs = self._pairs_at(q, moving)[0]
        return min((p.distance for p in pairs), default=0.25)

    def nearest_pair(self, q: np.ndarray, moving: tuple[str, ...] | None = None):
        """The nearest pair that `clearance` counts at q: (signed distance m, (body A, body B), the
        unit normal from B toward A in the torso frame), or None if no pair is within 25 cm."""
        pairs, query, plant_context = self._pairs_at(q, moving)
        if not pairs:
            return None
        nearest = min(pairs, key=lambda p: p.distance)
        inspector = query.inspector()
        bodies = tuple(self.plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
                       for g in (nearest.id_A, nearest.id_B))
        R_WT = self.adonis.torso_frame().CalcPoseInWorld(plant_context).rotation()
        return nearest.distance, bodies, R_WT.inverse().multiply(np.asarray(nearest.nhat_BA_W).ravel())

    def _pairs_at(self, q: np.ndarray, moving: tuple[str, ...] | None):
        """(the pairs `clearance` counts at q, the query object, the plant context) on the context
        of the `moving` arms (None: every pair)."""
        context = self._context if moving is None else self.segment_context(moving)
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        self.plant.SetPositions(plant_context, q)
        query = self.adonis.scene_graph.get_query_output_port().Eval(
            self.adonis.scene_graph.GetMyContextFromRoot(context))
        return self._counted(query, plant_context), query, plant_context

    def _counted(self, query, plant_context) -> list:
        """The signed-distance pairs within 25 cm that the clearance counts: all but a touching pair
        (`touches`) near its contact point and no deeper than the press allows."""
        pairs = query.ComputeSignedDistancePairwiseClosestPoints(0.25)
        if not self.touches:
            return pairs
        inspector = query.inspector()
        near = []  # the touches whose palm is within the zone, as {hand body, touched body}
        for touch in self.touches:
            p_TP = self.adonis.palm_frame(touch.hand).CalcPose(plant_context, self.adonis.torso_frame()).translation()
            if np.linalg.norm(p_TP - touch.p_T) <= TOUCH_ZONE_M:
                near.append({f"{touch.hand}_hand", touch.body})

        def touching(pair) -> bool:
            bodies = {self.plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name() for g in (pair.id_A, pair.id_B)}
            return bodies in near and pair.distance >= -(TOUCH_PRESS_M + 2e-3)
        return [p for p in pairs if not touching(p)]

    def touch_filter(self, touches) -> CollisionFilterDeclaration:
        """A filter that excludes each touch's pair (the hand and the body it touches)."""
        declaration = CollisionFilterDeclaration()
        for touch in touches:
            hand = self.plant.GetCollisionGeometriesForBody(self.plant.GetBodyByName(f"{touch.hand}_hand"))
            body = self.plant.GetCollisionGeometriesForBody(self.plant.GetBodyByName(touch.body))
            declaration.ExcludeBetween(GeometrySet(hand), GeometrySet(body))
        return declaration

    def closest_pair(self, q: np.ndarray) -> tuple[float, str]:
        """(signed distance, m; "body vs body") of the closest pair of bodies not joined by a joint at q."""
        nearest = self.nearest_pair(q)
        if nearest is None:
            return 0.25, "no pair within 25 cm"
        return nearest[0], " vs ".join(sorted(nearest[1]))

    def segment_context(self, moving: tuple[str, ...]):
        """A diagram context whose collision filters also exclude every pair of bodies outside the
        `moving` arms (cached per set of arms)."""
        if moving not in self._segment_contexts:
            context = self.diagram.CreateDefaultContext()
            scene_graph = self.adonis.scene_graph
            scene_graph.collision_filter_manager(scene_graph.GetMyMutableContextFromRoot(context)).Apply(
                CollisionFilterDeclaration().ExcludeWithin(self.still_geometries(moving)))
            self._segment_contexts[moving] = context
        return self._segment_contexts[moving]

    def still_geometries(self, moving: tuple[str, ...]) -> GeometrySet:
        """The collision geometries of every body outside the `moving` arms (their names start with the hand)."""
        instance = self.plant.GetModelInstanceByName("adonis")
        bodies = [self.plant.get_body(b) for b in self.plant.GetBodyIndices(instance)]
        return GeometrySet([g for body in bodies if not body.name().startswith(moving)
                            for g in self.plant.GetCollisionGeometriesForBody(body)])

    def still_clearance(self, q: np.ndarray, hands: tuple[str, ...]) -> float:
        """Smallest distance at posture q between two bodies outside the `hands`' arms, m."""
        self.plant.SetPositions(self._plant_context, q)
        query = self.adonis.scene_graph.get_query_output_port().Eval(self._sg_context)
        inspector = query.inspector()

        def moves(geometry) -> bool:
            return self.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry)).name().startswith(hands)
        return min((p.distance for p in self._counted(query, self._plant_context)
                    if not (moves(p.id_A) or moves(p.id_B))), default=0.25)

    def palm_W(self, q: np.ndarray, hand: str) -> np.ndarray:
        """p_WP: the palm centre in the world at posture q."""
        self.plant.SetPositions(self._plant_context, q)
        return self.adonis.palm_frame(hand).CalcPoseInWorld(self._plant_context).translation()

    def palm_T(self, q: np.ndarray, hand: str) -> np.ndarray:
        """p_TP: the palm centre in the torso frame at posture q."""
        self.plant.SetPositions(self._plant_context, q)
        return self.adonis.palm_frame(hand).CalcPose(self._plant_context, self.adonis.torso_frame()).translation()

    def target_W(self, q: np.ndarray, goal: Goal) -> np.ndarray:
        """p_WG: a Cartesian goal's target in the world at posture q."""
        self.plant.SetPositions(self._plant_context, q)
        return self.adonis.torso_frame().CalcPoseInWorld(self._plant_context).multiply(self.target_T(q, goal))

    def flaw(self, path, moving: tuple[str, ...]) -> float | None:
        """Where along a path of the `moving` arms (a spline over [0, 1], or a callable q(s)) it is
        worst, if anywhere it has a flaw (`badness` against the clearance `required_clearance`); None if nowhere."""
        def q_of(s: float) -> np.ndarray:
            return path(s) if callable(path) else path.value(s).ravel()

        required = required_clearance((self.clearance(q_of(0.0), moving), self.clearance(q_of(1.0), moving)),
                             self.settings.path_clearance_m)
        worst, badness = None, 0.0
        for s in np.linspace(0.0, 1.0, 4 * PATH_SAMPLES):
            bad = self.badness(q_of(s), required, moving)
            if bad > badness:
                worst, badness = float(s), bad
        return worst

    def badness(self, q: np.ndarray, clearance_m: float, moving: tuple[str, ...]) -> float:
        """> 0 where the `moving` arms come closer than `clearance_m` to anything (m) or q leaves the
        joint limits less `LIMIT_SLACK_DEG` (rad)."""
        lower, upper = self._spline_limits
        return max(clearance_m - self.clearance(q, moving), float(np.max(lower - q)), float(np.max(q - upper)))

    def joint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint bounds of every planned posture: `LIMIT_MARGIN_DEG` inside the limits, wrist flexion
        within `WRIST_FLEXION_MAX_DEG`."""
        lower, upper = self.lower.copy(), self.upper.copy()
        for i, name in enumerate(JOINT_NAMES):
            if name.endswith("wrist_flexion"):
                lower[i] = max(lower[i], -math.radians(WRIST_FLEXION_MAX_DEG))
                upper[i] = min(upper[i], math.radians(WRIST_FLEXION_MAX_DEG))
        return lower, upper


def segment_spline(q_start: np.ndarray, q_goal: np.ndarray, vias: list[tuple[float, np.ndarray]]):
    """The subtask's q_d over normalised time [0, 1], as `key_postures.JointTorquePlan` builds it
    with the minimum-jerk time scaling: the path the clearance check samples (a plan is for that
    time scaling only)."""
    knots = np.column_stack([q_start, *(v for _, v in vias), q_goal])
    return subtask_trajectory([0.0, *(f for f, _ in vias), 1.0], knots, "minimum_jerk")


def required_clearance(ends: tuple[float, float], clearance_m: float) -> float:
    """The clearance a path must keep: `clearance_m`, or 1 mm less than an end that has less (a pair
    that does not move, e.g. a resting hand by the thigh, can be no clearer on the way)."""
    return min(clearance_m, min(ends) - 1e-3)


def arm_indices(hand: str) -> list[int]:
    """The indices in q of the `hand`'s arm joints (shoulder to wrist)."""
    return [JOINT_NAMES.index(n) for n in ARM_JOINTS[hand]]

