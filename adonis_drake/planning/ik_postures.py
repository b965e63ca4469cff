"""Key postures from the dance by Drake's InverseKinematics: the plan both controllers read.

For every Cartesian goal of the dance the moving arm's seven joints are solved (every other joint
holds the previous posture) with
  - the palm centre within `PALM_TOLERANCE_M` of the target (landmark + offset, torso frame);
  - the palm normal within `PALM_NORMAL_TOLERANCE_DEG` of the inward surface normal at the target
    (or within `NAMED_PALM_NORMAL_TOLERANCE_DEG` of the one the dance names, e.g. the clap's),
    which SceneGraph gives as the gradient of the signed distance from the target to the goal's body;
  - at least `MIN_DISTANCE_M` between every pair of bodies not joined by a joint (all pairs: the
    palm is 2 cm off the skin, so the goal contact itself keeps a centimetre too);
  - wrist flexion within `WRIST_FLEXION_MAX_DEG` and `LIMIT_MARGIN_DEG` inside every limit (the
    wrist chart is singular at +-90 deg flexion, where the explicit PD would lose stability);
  - a cost that pulls the elbow toward a natural place for the landmark (`ELBOW_HINTS_T`: low
    across the chest for the shoulder and rib touches, out to the side behind the head and with the
    hands on the hips) plus a small one toward the previous posture (no needless motion).
A hand resting on an earlier goal may re-choose its arm's posture when the other hand needs the
room (its palm stays on its goal, within the same tolerances); the new arm posture then replaces
the old one from the subtask in which it reached that goal, if that earlier posture stays clear.

Joint-space goals are used as given. Each subtask's spline (`key_postures.make_joint_torque_plan`)
is then checked along its length, not only at the knots (clearance of the moving arms, joint
limits, the PD's stability). Where it fails, KinematicTrajectoryOptimization finds a collision-free
path (if need be through an intermediate posture drawn with a fixed seed), and samples of it,
timed by the minimum-jerk profile of its arc length, become via postures (`via_postures`). The
result is a `JointTorquePostures` (the posture file's own type, so a file can still override it),
cached by a hash of its inputs.
"""

import hashlib
import json
import math
import pathlib
from dataclasses import asdict, dataclass

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.multibody.inverse_kinematics import InverseKinematics, MinimumDistanceLowerBoundConstraint
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import Solve
from pydrake.trajectories import BsplineTrajectory

from adonis_drake.model import (
    ARM_JOINTS,
    HANDS,
    JOINT_NAMES,
    MODEL_PATH,
    NUM_DOF,
    REPO_ROOT,
    make_adonis_diagram,
    pd_stability_number,
    positions_from_mapping,
)
from adonis_drake.planning import key_postures
from adonis_drake.planning.key_postures import (
    JointTorquePostures,
    KeyPosture,
    ViaPosture,
    minimum_jerk_fraction,
    subtask_trajectory,
)
from adonis_drake.tasks import Goal, Subtask, Task, TaskError

PALM_TOLERANCE_M = 0.003
PALM_NORMAL_TOLERANCE_DEG = 20.0
# A palm normal the dance names (a Reach's palm_normal_T) is judged within 15 deg: planned within 10.
NAMED_PALM_NORMAL_TOLERANCE_DEG = 10.0
MIN_DISTANCE_M = 0.01
WRIST_FLEXION_MAX_DEG = 35.0
LIMIT_MARGIN_DEG = 5.0
PATH_CLEARANCE_M = 0.005  # a spline closer than this somewhere gets via postures
CLEARANCE_RAMP_M = 0.25  # an optimised path's bound rises this much per unit of its parameter off an end
VIA_CLEARANCE_M = 0.03  # room a via posture keeps: the arm passes it at speed
MAX_VIAS = 12  # per subtask
MIN_VIA_SPACING = 0.02  # of a subtask's time between vias
RHYTHM_SAMPLES_PER_CYCLE = 16  # IK samples of an oscillating subtask: the spline through them is its q_d
LIMIT_SLACK_DEG = 2.0  # how close to a joint limit a spline may come between its knots
STABILITY_MAX = 0.9  # dt * lambda_max(M^-1 Kd) along a spline, default joint-torque gains (< 1 is stable)
PATH_CONTROL_POINTS = 10  # of the B-spline path that KinematicTrajectoryOptimization shapes
DETOURS_COMPARED = 3  # working detours compared by length before the shortest is taken
DETOUR_CANDIDATES = 12  # intermediate postures tried when no direct path is found
PATH_SAMPLES = 25  # minimum-distance constraints along an optimised path (the check samples 4x as many)
STARTS = 12  # initial guesses per IK problem (the first is the previous posture)
ELBOW_COST = 200.0  # weight of |p_T_elbow - hint|^2, 1/m^2
POSTURE_COST = 0.05  # weight of |q - q_previous|^2, 1/rad^2

# Where a natural dancer's elbow goes for a palm at each landmark, torso frame (m) for the right
# hand; the left hand mirrors y. Shoulder joint at (0, -0.2, 0.33); hints are reachable points.
ELBOW_HINTS_T = {
    "left_shoulder_top": (0.22, -0.02, 0.24),  # low in front, the forearm across the chest
    "right_shoulder_top": (0.22, -0.02, 0.24),  # (as seen by the hand crossing to it)
    "left_ribs": (0.15, -0.17, 0.10),  # low in front, beside the body
    "right_ribs": (0.15, -0.17, 0.10),
    "head_back": (-0.02, -0.35, 0.55),  # out to the side, above the shoulder
    "right_hip": (-0.04, -0.40, 0.17),  # out to the side
    "left_hip": (-0.04, -0.40, 0.17),
}
CACHE_DIR = REPO_ROOT / ".cache" / "ik_postures"


@dataclass(frozen=True)
class Settings:
    """What the planner's result depends on besides the dance and the model (a cache-key input)."""

    palm_tolerance_m: float = PALM_TOLERANCE_M
    palm_normal_tolerance_deg: float = PALM_NORMAL_TOLERANCE_DEG
    named_palm_normal_tolerance_deg: float = NAMED_PALM_NORMAL_TOLERANCE_DEG
    min_distance_m: float = MIN_DISTANCE_M
    path_clearance_m: float = PATH_CLEARANCE_M
    via_clearance_m: float = VIA_CLEARANCE_M
    # Per-joint damping (N m s/rad) of the servos that will track the plan: every planned spline keeps
    # dt * lambda_max(M^-1 Kd) below STABILITY_MAX; empty: not checked.
    stability_kd: tuple[float, ...] = ()


def elbow_hint_T(landmark: str, hand: str) -> np.ndarray:
    """The elbow's natural place for this hand's palm at `landmark`, torso frame (m)."""
    x, y, z = ELBOW_HINTS_T.get(landmark, (0.15, -0.30, 0.15))
    return np.array([x, y if hand == "right" else -y, z])


class IkPlanner:
    """Solves the dance's key and via postures on one diagram (plant + SceneGraph) of the model."""

    def __init__(self, task: Task, settings: Settings = Settings(), *, dance_path: pathlib.Path | str | None = None):
        self.task, self.settings, self.dance_path = task, settings, dance_path
        self.diagram, self.adonis = make_adonis_diagram()
        self.plant = self.adonis.plant
        self._lower = self.adonis.position_lower_limits() + math.radians(LIMIT_MARGIN_DEG)
        self._upper = self.adonis.position_upper_limits() - math.radians(LIMIT_MARGIN_DEG)
        self._context = self.diagram.CreateDefaultContext()
        self._plant_context = self.plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = self.adonis.scene_graph.GetMyContextFromRoot(self._context)
        self._segment_contexts: dict[tuple[str, ...], object] = {}
        self._spline_limits = (self.adonis.position_lower_limits() + math.radians(LIMIT_SLACK_DEG),
                               self.adonis.position_upper_limits() - math.radians(LIMIT_SLACK_DEG))
        self._kd, self._step = np.asarray(settings.stability_kd, dtype=float), self.plant.time_step()

    # -- geometry -----------------------------------------------------------------------------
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
            out[hand] = (p_TG, self.surface_normal_T(q, goal, p_TG), tolerance)
        return out

    def clearance(self, q: np.ndarray, moving: tuple[str, ...] | None = None) -> float:
        """Smallest signed distance over every pair of bodies not joined by a joint, m; with `moving`
        (hands), only the pairs with a body of those arms (the others keep their distance)."""
        context = self._context if moving is None else self.segment_context(moving)
        self.plant.SetPositions(self.plant.GetMyMutableContextFromRoot(context), q)
        query = self.adonis.scene_graph.get_query_output_port().Eval(
            self.adonis.scene_graph.GetMyContextFromRoot(context))
        return min((p.distance for p in query.ComputeSignedDistancePairwiseClosestPoints(0.25)), default=0.25)

    def segment_context(self, moving: tuple[str, ...]):
        """A diagram context whose collision filters also exclude every pair of bodies outside the
        `moving` arms (cached per set of arms)."""
        if moving not in self._segment_contexts:
            context = self.diagram.CreateDefaultContext()
            scene_graph = self.adonis.scene_graph
            scene_graph.collision_filter_manager(scene_graph.GetMyMutableContextFromRoot(context)).Apply(
                CollisionFilterDeclaration().ExcludeWithin(self._still_geometries(moving)))
            self._segment_contexts[moving] = context
        return self._segment_contexts[moving]

    def _still_geometries(self, moving: tuple[str, ...]) -> GeometrySet:
        """The collision geometries of every body outside the `moving` arms (their names start with the hand)."""
        instance = self.plant.GetModelInstanceByName("adonis")
        bodies = [self.plant.get_body(b) for b in self.plant.GetBodyIndices(instance)]
        return GeometrySet([g for body in bodies if not body.name().startswith(moving)
                            for g in self.plant.GetCollisionGeometriesForBody(body)])

    # -- one IK problem -----------------------------------------------------------------------
    def solve(self, q_prev: np.ndarray, free: list[str], *, palms: dict[str, tuple[np.ndarray, np.ndarray, float]],
              elbows: dict[str, np.ndarray], min_distance_m: float, reference: np.ndarray | None = None,
              guess: np.ndarray | None = None, exempt_still_pairs: bool = False) -> np.ndarray | None:
        """A posture moving only the `free` arms from q_prev, with each palm in `palms` at its torso-frame
        target (p_TG, inward normal, its tolerance in degrees), the clearance bound and inside the PD
        stability bound; None if no start converges. With `exempt_still_pairs`, where two bodies
        outside the moving arms are already closer than the bound (at rest the hanging arms are 0.5 cm
        from the hips, which no posture of the other arm can change), the bound is retried on the
        pairs with a moving body.

        Costs: the posture toward `reference` (default q_prev) and the elbows toward `elbows` (torso
        frame). The elbow cost is a preference: a feasible posture is found without it first (from
        `guess`, default the reference, then starts perturbed with a fixed seed), then polished with
        it; if the polish fails, the feasible posture stands."""
        reference = q_prev if reference is None else reference
        moving = sorted(JOINT_NAMES.index(n) for hand in free for n in ARM_JOINTS[hand])
        first = q_prev.copy()
        first[moving] = (reference if guess is None else guess)[moving]
        filters = [False] + ([True] if exempt_still_pairs and self._still_clearance(q_prev, tuple(free))
                             < min_distance_m - 1e-3 else [])
        solution = None
        for only_moving in filters:
            feasible, q, _ = self._program(q_prev, moving, palms, {}, min_distance_m, reference, free, only_moving)
            rng = np.random.default_rng(0)  # the same starts on every run: the plan is reproducible
            for start in range(STARTS):
                start_q = first.copy()
                if start:
                    start_q[moving] = np.clip(first[moving] + rng.normal(0.0, 0.6, len(moving)),
                                              self._lower[moving], self._upper[moving])
                feasible.SetInitialGuess(q, start_q)
                result = Solve(feasible)
                if result.is_success() and self._instability(result.GetSolution(q)) <= 0:
                    solution = result.GetSolution(q)
                    break
            if solution is not None:
                break
        if solution is None or not elbows:
            return solution
        polish, q, _ = self._program(q_prev, moving, palms, elbows, min_distance_m, reference, free, only_moving)
        for start_q in (first, solution):
            polish.SetInitialGuess(q, start_q)
            result = Solve(polish)
            if result.is_success() and self._instability(result.GetSolution(q)) <= 0:
                return result.GetSolution(q)
        return solution

    def _still_clearance(self, q: np.ndarray, hands: tuple[str, ...]) -> float:
        """Smallest distance at posture q between two bodies outside the `hands`' arms, m."""
        self.plant.SetPositions(self._plant_context, q)
        query = self.adonis.scene_graph.get_query_output_port().Eval(self._sg_context)
        inspector = query.inspector()

        def moves(geometry) -> bool:
            return self.plant.GetBodyFromFrameId(inspector.GetFrameId(geometry)).name().startswith(hands)
        return min((p.distance for p in query.ComputeSignedDistancePairwiseClosestPoints(0.25)
                    if not (moves(p.id_A) or moves(p.id_B))), default=0.25)

    def _program(self, q_prev, moving, palms, elbows, min_distance_m, reference, hands, only_moving=False):
        """The IK program of `solve` (its MathematicalProgram, decision variables q, the IK object);
        with `only_moving` the distance bound covers only the pairs with a body of the `hands`' arms."""
        context = (self.segment_context(tuple(hands)).Clone() if only_moving else self.diagram.CreateDefaultContext())
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        ik = InverseKinematics(self.plant, plant_context, with_joint_limits=False)
        q, prog, torso = ik.q(), ik.get_mutable_prog(), self.adonis.torso_frame()
        tol = self.settings.palm_tolerance_m
        for hand, (p_TG, n_T, normal_tolerance_deg) in palms.items():
            palm = self.adonis.palm_frame(hand)
            ik.AddPositionConstraint(palm, np.zeros(3), torso, p_TG - tol, p_TG + tol)
            ik.AddAngleBetweenVectorsConstraint(torso, -n_T, palm, np.array([0.0, 0.0, 1.0]), 0.0,
                                                math.radians(normal_tolerance_deg))
        for hand, p_T in elbows.items():
            ik.AddPositionCost(torso, p_T, self.plant.GetBodyByName(f"{hand}_forearm").body_frame(), np.zeros(3),
                               ELBOW_COST * np.eye(3))
        ik.AddMinimumDistanceLowerBoundConstraint(min_distance_m, 0.04)  # (bound, influence offset)
        lower, upper = self.joint_bounds()
        for i in range(NUM_DOF):
            if i in moving:
                prog.AddBoundingBoxConstraint(lower[i], upper[i], q[i])
            else:
                prog.AddBoundingBoxConstraint(q_prev[i], q_prev[i], q[i])
        prog.AddQuadraticErrorCost(POSTURE_COST * np.eye(NUM_DOF), reference, q)
        return prog, q, ik

    # -- the dance ----------------------------------------------------------------------------
    def key_postures(self) -> list[np.ndarray]:
        """The posture at the end of every subtask, in order (see the module docstring); the samples
        of each oscillating subtask go to `self.rhythms`."""
        q, out = np.zeros(NUM_DOF), []
        self.rhythms: dict[int, list[tuple[float, np.ndarray]]] = {}
        held: dict[str, tuple[int, np.ndarray, np.ndarray, str]] = {}  # hand -> (subtask index, p_TG, n_T, landmark)
        for k, s in enumerate(self.task.subtasks):
            for hand, goal in s.hand_goals():
                if goal.kind == "joint_posture":
                    q = positions_from_mapping(goal.joints_deg, degrees=True, base=q)
                    held.pop(hand, None)
            goals = {hand: goal for hand, goal in s.hand_goals() if goal.kind == "cartesian"}
            if s.oscillation is not None:
                q = self._rhythm(k, s, q, goals)
                out.append(q)
                continue
            if not goals:
                out.append(q)
                continue
            palms = self.palm_targets(q, goals)
            elbows = {hand: elbow_hint_T(goal.landmark, hand) for hand, goal in goals.items()}
            q_new = self.solve(q, list(goals), palms=palms, elbows=elbows, min_distance_m=self.settings.min_distance_m,
                               exempt_still_pairs=True)
            other = HANDS[1 - HANDS.index(s.hand)]
            if q_new is None and len(goals) == 1 and other in held:
                # The hand resting on an earlier goal makes room: both arms are solved together.
                first, p_other, n_other, tolerance_other, landmark = held[other]
                # Started from before the resting hand moved: its arm re-chooses its way to its goal.
                q_new = self.solve(q, list(HANDS), palms={**palms, other: (p_other, n_other, tolerance_other)},
                                   elbows={**elbows, other: elbow_hint_T(landmark, other)},
                                   min_distance_m=self.settings.min_distance_m,
                                   guess=out[first - 1] if first else np.zeros(NUM_DOF))
                if q_new is not None and not self._back_propagate(out, first, other, q_new):
                    q_new = None
            if q_new is None:
                targets = " and ".join(f"the {hand} palm at {goal.landmark} + {list(goal.offset_T_m)}"
                                       for hand, goal in goals.items())
                raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                f"no posture puts {targets} facing its target's way (within "
                                f"{self.settings.palm_normal_tolerance_deg:g} deg) with "
                                f"{self.settings.min_distance_m * 100:g} cm between every pair of body parts "
                                f"(subtask {s.id}); move the target or give a posture file (postures_path)")
            for hand, goal in goals.items():
                held[hand] = (k, *palms[hand], goal.landmark)
            q = q_new
            out.append(q)
        return out

    def _rhythm(self, k: int, s: Subtask, q_start: np.ndarray, goals: dict[str, Goal]) -> np.ndarray:
        """Samples of an oscillating subtask (`RHYTHM_SAMPLES_PER_CYCLE` a cycle): the oscillation's
        joints on their course, each hand with a Cartesian goal kept on it by IK (its arm re-solved at
        every sample, nearest the last: no elbow preference, whose pull made the next sample's
        problem fail to converge). Stored in `self.rhythms[k]` as (fraction, posture); returns the last."""
        osc = s.oscillation
        index = {name: JOINT_NAMES.index(name) for name in osc.amplitudes_deg}
        start = {name: float(q_start[i]) for name, i in index.items()}
        for hand, goal in goals.items():
            p_WP = self.palm_W(q_start, hand)
            p_WG = self.target_W(q_start, goal)
            if np.linalg.norm(p_WP - p_WG) > 2 * self.settings.palm_tolerance_m:
                raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                f"an oscillation keeps the hands where they are, but the {hand} palm starts "
                                f"{np.linalg.norm(p_WP - p_WG) * 100:.1f} cm from {goal.landmark} + offset: "
                                f"reach it in an earlier step")
        n = osc.cycles * RHYTHM_SAMPLES_PER_CYCLE
        samples, q = [], q_start
        for j in range(1, n + 1):
            fraction = j / n
            q_j = q.copy()
            for name, angle in osc.angles_rad(fraction * osc.duration_s, start).items():
                q_j[index[name]] = angle
            if goals:
                palms = self.palm_targets(q_j, goals)
                solved = None
                for guess in (q, q_start):  # from the last sample, else from where the oscillation began
                    solved = solved if solved is not None else self.solve(
                        q_j, list(goals), palms=palms, elbows={}, min_distance_m=self.settings.min_distance_m,
                        reference=q_j, guess=guess)
                if solved is None:
                    raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                    f"no posture keeps the {' and '.join(goals)} palm(s) on their goals at "
                                    f"{fraction:.0%} of the oscillation of subtask {s.id}, with "
                                    f"{self.settings.min_distance_m * 100:g} cm between every pair of body parts; "
                                    f"reduce its amplitudes")
                q_j = solved
            samples.append((fraction, q_j))
            q = q_j
        self.rhythms[k] = samples[:-1]
        return samples[-1][1]

    def palm_W(self, q: np.ndarray, hand: str) -> np.ndarray:
        """p_WP: the palm centre in the world at posture q."""
        self.plant.SetPositions(self._plant_context, q)
        return self.adonis.palm_frame(hand).CalcPoseInWorld(self._plant_context).translation()

    def target_W(self, q: np.ndarray, goal: Goal) -> np.ndarray:
        """p_WG: a Cartesian goal's target in the world at posture q."""
        self.plant.SetPositions(self._plant_context, q)
        return self.adonis.torso_frame().CalcPoseInWorld(self._plant_context).multiply(self.target_T(q, goal))

    def _back_propagate(self, postures: list[np.ndarray], first: int, hand: str, q_new: np.ndarray) -> bool:
        """Gives `hand`'s arm its posture from q_new from subtask `first` on, if every posture it
        enters stays clear; postures are changed only on success."""
        index = [JOINT_NAMES.index(n) for n in ARM_JOINTS[hand]]
        changed = []
        for q in postures[first:]:
            q = q.copy()
            q[index] = q_new[index]
            if self.clearance(q) < self.settings.min_distance_m - 1e-4:
                return False
            changed.append(q)
        postures[first:] = changed
        return True

    def via_postures(self, q_start: np.ndarray, q_goal: np.ndarray) -> list[tuple[float, np.ndarray]] | None:
        """(fraction, posture) vias that keep the segment q_start -> q_goal clear along its spline, or
        None if none are found.

        A direct spline that stays `path_clearance_m` clear needs none. Otherwise Drake's
        KinematicTrajectoryOptimization finds a collision-free path (minimum distance at
        `PATH_SAMPLES` points, shortest length), first from the straight line, then through one
        intermediate posture with room, drawn with a fixed seed (up to `DETOUR_CANDIDATES`); the
        path is sampled into vias until the spline through them is clear too."""
        moving = tuple(h for h in HANDS if not np.allclose(q_start[arm_indices(h)], q_goal[arm_indices(h)]))
        if not moving or self.flaw(segment_spline(q_start, q_goal, []), moving) is None:
            return []
        path = self._optimised_path(q_start, q_goal, moving)
        if path is not None:
            return self._vias_along(q_start, q_goal, path, moving)
        rng = np.random.default_rng(0)  # the same candidates on every run: the plan is reproducible
        # Shoulders and elbows drawn at random; the wrists midway (random wrists make the hand's
        # chart nearly singular, where the explicit PD loses stability).
        index = [i for h in moving for i in arm_indices(h)[:4]]
        found = []  # (joint-space length, vias) of the detours that work
        for _ in range(DETOUR_CANDIDATES):
            q_random = 0.5 * (q_start + q_goal)
            q_random[index] = rng.uniform(self._lower[index], self._upper[index])
            detour = self._with_room(q_random, list(moving))
            if detour is None or self._badness(detour, self.settings.path_clearance_m, moving) > 0:
                continue
            first = self._optimised_path(q_start, detour, moving)
            second = first and self._optimised_path(detour, q_goal, moving)
            vias = second and self._vias_along(q_start, q_goal, _joined(first, second), moving)
            if vias:
                knots = [q_start, *(q for _, q in vias), q_goal]
                found.append((sum(np.linalg.norm(b - a) for a, b in zip(knots, knots[1:], strict=False)), vias))
                if len(found) == DETOURS_COMPARED:
                    break
        return min(found, key=lambda f: f[0])[1] if found else None  # the shortest: the least hurried

    def _optimised_path(self, q_start, q_goal, moving):
        """`_sound_path` with the bound rising off the ends, else with the ends' bound all along (a
        goal in a tight place, e.g. a hand over a crossed forearm, leaves no room to rise)."""
        return self._sound_path(q_start, q_goal, moving, CLEARANCE_RAMP_M) or self._sound_path(
            q_start, q_goal, moving, 0.0)

    def _sound_path(self, q_start, q_goal, moving, ramp_m):
        """A collision-free path q(s), s in [0, 1], from KinematicTrajectoryOptimization, or None. Its
        minimum distance is `via_clearance_m`, or less if an end has less (`required_clearance`)."""
        context = self.diagram.CreateDefaultContext()
        scene_graph = self.adonis.scene_graph
        scene_graph.collision_filter_manager(scene_graph.GetMyMutableContextFromRoot(context)).Apply(
            CollisionFilterDeclaration().ExcludeWithin(self._still_geometries(moving)))
        trajopt = KinematicTrajectoryOptimization(NUM_DOF, PATH_CONTROL_POINTS, 4, 1.0)
        fixed = [i for i in range(NUM_DOF) if i not in {j for h in moving for j in arm_indices(h)}]
        lower, upper = self.joint_bounds()
        lower[fixed], upper[fixed] = q_start[fixed], q_start[fixed]
        trajopt.AddPositionBounds(lower, upper)
        trajopt.AddPathLengthCost(1.0)
        zero = np.zeros((NUM_DOF, 1))
        for s, q in ((0.0, q_start), (1.0, q_goal)):
            trajopt.AddPathPositionConstraint(q, q, s)
            trajopt.AddPathVelocityConstraint(zero, zero, s)
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        # Only pairs with a moving body are bounded (the others keep their distance); off the ends,
        # which may be in touch at 1 cm, the bound rises by `ramp_m` per unit of s up to the via clearance.
        ends = min(self.clearance(q_start, moving), self.clearance(q_goal, moving)) - 1e-3
        for s in np.linspace(0.0, 1.0, PATH_SAMPLES)[1:-1]:
            bound = min(self.settings.via_clearance_m, ends + ramp_m * min(s, 1.0 - s))
            trajopt.AddPathPositionConstraint(
                MinimumDistanceLowerBoundConstraint(self.plant, bound, plant_context, None, 0.04), s)
        trajopt.SetInitialGuess(BsplineTrajectory(trajopt.basis(), [
            (q_start + (q_goal - q_start) * f).reshape(-1, 1) for f in np.linspace(0.0, 1.0, PATH_CONTROL_POINTS)]))
        # Judged by the clearance along it, not SNOPT's flag (which also fails on tolerances of the cost).
        trajectory = trajopt.ReconstructTrajectory(Solve(trajopt.prog()))

        def path(s: float) -> np.ndarray:
            return trajectory.value(s * trajectory.end_time()).ravel()

        return path if self.flaw(path, moving) is None else None

    def _vias_along(self, q_start, q_goal, path, moving) -> list[tuple[float, np.ndarray]] | None:
        """Vias sampled from a sound path q(s) and timed along it by the minimum-jerk profile of its
        joint-space arc length (a bell of speed, as a human reach has): at every eighth of its arc
        length, then wherever the trajectory through them has a flaw, until it has none (at most
        MAX_VIAS). The optimiser's own parameter s is not a time: its speed along the path is uneven."""
        s = np.linspace(0.0, 1.0, 400)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff([path(x) for x in s], axis=0), axis=1))])
        arc /= arc[-1]
        taus = np.linspace(0.0, 1.0, 2001)
        covered = minimum_jerk_fraction(taus)

        def at(tau: float) -> np.ndarray:
            return path(float(np.interp(minimum_jerk_fraction(tau), arc, s)))

        vias = [(tau, at(tau)) for tau in (float(np.interp(k / 8, covered, taus)) for k in range(1, 8))]
        while (worst := self.flaw(segment_spline(q_start, q_goal, vias), moving)) is not None:
            if len(vias) == MAX_VIAS or any(abs(worst - f) < MIN_VIA_SPACING for f, _ in vias):
                return None
            vias = sorted([*vias, (worst, at(worst))], key=lambda v: v[0])
        return vias

    def flaw(self, path, moving: tuple[str, ...]) -> float | None:
        """Where along a path of the `moving` arms (a spline over [0, 1], or a callable q(s)) it is
        worst, if anywhere it has a flaw (`_badness` against the clearance `required_clearance`); None if nowhere."""
        def q_of(s: float) -> np.ndarray:
            return path(s) if callable(path) else path.value(s).ravel()

        required = required_clearance((self.clearance(q_of(0.0), moving), self.clearance(q_of(1.0), moving)),
                             self.settings.path_clearance_m)
        worst, badness = None, 0.0
        for s in np.linspace(0.0, 1.0, 4 * PATH_SAMPLES):
            bad = self._badness(q_of(s), required, moving)
            if bad > badness:
                worst, badness = float(s), bad
        return worst

    def _badness(self, q: np.ndarray, clearance_m: float, moving: tuple[str, ...]) -> float:
        """> 0 where the `moving` arms come closer than `clearance_m` to anything, q leaves the joint
        limits (less `LIMIT_SLACK_DEG`)
        or the explicit PD's stability bound (`STABILITY_MAX`), in metres of clearance."""
        lower, upper = self._spline_limits
        return max(clearance_m - self.clearance(q, moving), float(np.max(lower - q)),
                   float(np.max(q - upper)), self._instability(q))

    def _instability(self, q: np.ndarray) -> float:
        """How far (scaled to metres of clearance: 0.01 per unit) q is past the PD stability bound."""
        if not len(self._kd):
            return 0.0
        return 0.01 * (pd_stability_number(self.adonis, self._kd, q, self._step, self._plant_context) - STABILITY_MAX)

    def joint_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint bounds of every planned posture: `LIMIT_MARGIN_DEG` inside the limits, wrist flexion
        within `WRIST_FLEXION_MAX_DEG`."""
        lower, upper = self._lower.copy(), self._upper.copy()
        for i, name in enumerate(JOINT_NAMES):
            if name.endswith("wrist_flexion"):
                lower[i] = max(lower[i], -math.radians(WRIST_FLEXION_MAX_DEG))
                upper[i] = min(upper[i], math.radians(WRIST_FLEXION_MAX_DEG))
        return lower, upper

    def _with_room(self, q_ref: np.ndarray, moving: list[str]) -> np.ndarray | None:
        """The posture nearest q_ref with as much room as IK finds (via clearance, or half of it)."""
        for room in (self.settings.via_clearance_m, 0.5 * self.settings.via_clearance_m):
            via = self.solve(q_ref, moving, palms={}, elbows={}, min_distance_m=room, reference=q_ref)
            if via is not None:
                return via
        return None

    def postures(self) -> JointTorquePostures:
        """Key and via postures of the whole dance, as the posture file's type."""
        keys = self.key_postures()
        out, q_prev = [], np.zeros(NUM_DOF)
        for k, (s, q) in enumerate(zip(self.task.subtasks, keys, strict=True)):
            if k in self.rhythms:
                out.append(KeyPosture(subtask=s.id, note="the last sample of the oscillation", joints_deg=_degrees(q),
                                      timed=True, vias=[ViaPosture(fraction=round(f, 6), note="a sample of the "
                                                                   "oscillation, held goals kept by IK",
                                                                   joints_deg=_degrees(v))
                                                        for f, v in self.rhythms[k]]))
                q_prev = q
                continue
            vias = self.via_postures(q_prev, q)
            if vias is None:
                path = segment_spline(q_prev, q, [])
                worst = min(self.clearance(path.value(f).ravel()) for f in np.linspace(0.0, 1.0, PATH_SAMPLES))
                raise TaskError(self.dance_path, self.task.where(k),
                                f"no collision-free path to subtask {s.id}'s goal: the direct spline comes "
                                f"{-worst * 100:.1f} cm into the body and no collision-free path was found")
            note = ("the dance's joint goal; other joints hold" if s.goal.kind == "joint_posture" else
                    f"IK: palm on {s.goal.landmark} + offset, facing its way within "
                    f"{self.settings.palm_normal_tolerance_deg:g} deg, >= {self.settings.min_distance_m * 100:g} cm "
                    "between unjoined bodies, elbow toward its natural place")
            out.append(KeyPosture(subtask=s.id, note=note, joints_deg=_degrees(q),
                                  vias=[ViaPosture(fraction=round(f, 4), note="a sample of the collision-free "
                                                   "path (KinematicTrajectoryOptimization)", joints_deg=_degrees(v))
                                        for f, v in vias]))
            q_prev = q
        return JointTorquePostures(source="adonis_drake.planning.ik_postures", postures=out)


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


def _joined(first, second):
    """The path that runs `first` over s in [0, 1/2] and `second` over [1/2, 1]."""
    return lambda s: first(2 * s) if s <= 0.5 else second(2 * s - 1)


def arm_indices(hand: str) -> list[int]:
    """The indices in q of the `hand`'s arm joints (shoulder to wrist)."""
    return [JOINT_NAMES.index(n) for n in ARM_JOINTS[hand]]


def _degrees(q: np.ndarray) -> dict[str, float]:
    return {n: float(math.degrees(q[i])) for i, n in enumerate(JOINT_NAMES)}


def cache_key(task: Task, settings: Settings) -> str:
    """SHA-256 of everything the plan depends on: the dance's subtasks (ids, hands, goals; not their
    durations or wording: the plan is in fractions of each subtask's time), the model file, the
    settings and the source of this planner and of the trajectory it checks (a changed planner or
    spline never reuses an older plan)."""
    sources = [pathlib.Path(__file__), pathlib.Path(key_postures.__file__)]
    subtasks = [{"id": s.id, "hand": s.hand, "goal": asdict(s.goal),
                 **({"other_goal": asdict(s.other_goal)} if s.other_goal else {}),
                 **({"oscillation": asdict(s.oscillation)} if s.oscillation else {})} for s in task.subtasks]
    payload = json.dumps({"subtasks": subtasks, "settings": asdict(settings),
                          "model": hashlib.sha256(MODEL_PATH.read_bytes()).hexdigest(),
                          "planner": [hashlib.sha256(p.read_bytes()).hexdigest() for p in sources]}, sort_keys=True)
    return hashlib.sha256(payload.encode()).hexdigest()


_PLANNED: dict[str, JointTorquePostures] = {}  # this process's plans, by cache key


def plan_postures(task: Task, *, dance_path: pathlib.Path | str | None = None, settings: Settings = Settings(),
                  cache_dir: pathlib.Path | None = CACHE_DIR) -> JointTorquePostures:
    """The dance's key postures by IK. The same dance, model and settings give the same plan, read
    from the cache after the first time (the cache holds the posture file's YAML; deleting it re-plans).
    `dance_path` names the dance in errors (a goal no collision-free posture reaches)."""
    return key_postures.cached_postures(cache_key(task, settings), cache_dir, _PLANNED,
                                        lambda: IkPlanner(task, settings, dance_path=dance_path).postures())
