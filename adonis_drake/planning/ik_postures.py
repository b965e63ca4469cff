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
    wrist's three-joint chart is singular at +-90 deg flexion, where the pronation and deviation
    axes line up and a small turn of the hand takes large joint speeds);
  - a cost that pulls the elbow toward a natural place for the landmark (`ELBOW_HINTS_T`: low
    across the chest for the shoulder and rib touches, out to the side behind the head and with the
    hands on the hips) plus a small one toward the previous posture (no needless motion).
A subtask with a gaze (`!LookAt`) then turns the neck alone so that the eyes look at its target (a
palm where the posture puts it, or a landmark plus offset) within the narrowest of `GAZE_CONES_DEG`
that the neck's limits allow without bringing a body part closer to another; an oscillation turns
it at every sample, reaching the gaze over the oscillation's onset ramp.
A hand resting on an earlier goal may re-choose its arm's posture when the other hand needs the
room (its palm stays on its goal, within the same tolerances); the new arm posture then replaces
the old one from the subtask in which it reached that goal, if that earlier posture stays clear.


Each subtask's spline is then checked along its length and, where it fails, given via postures
along a collision-free path (`collision_free_paths`). The result is a `PosturePlan` (the
posture file's own type, so a file can still override it), stored by a hash of its inputs
(`plan_store`).
"""

import hashlib
import math
import pathlib
from dataclasses import asdict

import numpy as np
from pydrake.multibody.inverse_kinematics import DistanceConstraint, InverseKinematics
from pydrake.solvers import Solve

from adonis_drake.model import ARM_JOINTS, HANDS, JOINT_NAMES, MODEL_PATH, NUM_DOF, positions_from_mapping
from adonis_drake.planning import collision_free_paths, key_postures, plan_geometry, plan_store
from adonis_drake.planning.collision_free_paths import via_postures, vias_between_touches
from adonis_drake.planning.key_postures import KeyPosture, PosturePlan, ViaPosture, degrees_by_joint
from adonis_drake.planning.plan_geometry import (
    LIMIT_MARGIN_DEG,
    LIMIT_SLACK_DEG,
    PATH_SAMPLES,
    TOUCH_APPROACH_M,
    TOUCH_PALM_TOLERANCE_M,
    TOUCH_PRESS_M,
    WRIST_FLEXION_MAX_DEG,
    PlanGeometry,
    Settings,
    Touch,
    segment_spline,
)
from adonis_drake.planning.progress import PlanProgress
from adonis_drake.tasks import Goal, Subtask, Task, TaskError
from adonis_drake.tasks import schema as tasks_schema
from adonis_drake.tasks.schema import GAZE_PALMS, Gaze

RHYTHM_SAMPLES_PER_CYCLE = 16  # IK samples of an oscillating subtask: the spline through them is its q_d
STARTS = 12  # initial guesses per IK problem (the first is the previous posture)
WIDE_STARTS = 40  # the last resort's initial guesses, across the joints' whole range
ELBOW_COST = 200.0  # weight of |p_T_elbow - hint|^2, 1/m^2
POSTURE_COST = 0.05  # weight of |q - q_previous|^2, 1/rad^2
# Two palms touching each other meet with their centres this close (a flat clap: the palm gap is
# to be at most 1 cm, and the press slides the palms by a few millimetres in the runs).
PALMS_MEET_M = 0.004
NECK_JOINTS = ("neck_flexion", "neck_lateral_bend", "neck_rotation")
# A gaze looks at its target within the first of these cones (half angles, deg) that the neck's
# limits allow: a hand behind the head is looked toward as far as the neck turns.
GAZE_CONES_DEG = (2.0, 10.0, 20.0, 40.0, 90.0)
# The cost of the neck's posture toward a gaze, per joint (flexion, lateral bend, rotation): the
# nod and the turn cost their change from where the neck was, the tilt to the side its whole angle
# (people nod and turn the head to look; a tilt is the last resort, and it does not linger).
NECK_TURN_COST = (1.0, 10.0, 1.0)

# Where a natural dancer's elbow goes for a palm at each landmark, torso frame (m) for the right
# hand; the left hand mirrors y. Shoulder joint at (0, -0.2, 0.33); hints are reachable points.
ELBOW_HINTS_T = {
    # In front of the chest at shoulder height, the forearm rising across it (as seen by the hand
    # crossing to that shoulder): lower, the elbow of 5 sank on the tapered forearm and left the
    # other hand of 6 no way under it.
    "left_shoulder_top": (0.26, -0.10, 0.29),
    "right_shoulder_top": (0.26, -0.10, 0.29),
    "left_ribs": (0.15, -0.17, 0.10),  # low in front, beside the body
    "right_ribs": (0.15, -0.17, 0.10),
    "head_back": (-0.02, -0.35, 0.55),  # out to the side, above the shoulder
    "right_hip": (-0.04, -0.40, 0.17),  # out to the side
    "left_hip": (-0.04, -0.40, 0.17),
}


def elbow_hint_T(landmark: str, hand: str) -> np.ndarray:
    """The elbow's natural place for this hand's palm at `landmark`, torso frame (m)."""
    x, y, z = ELBOW_HINTS_T.get(landmark, (0.15, -0.30, 0.15))
    return np.array([x, y if hand == "right" else -y, z])


class IkPlanner(PlanGeometry):
    """Solves the dance's key and via postures (its geometry and checks: `PlanGeometry`)."""

    progress: PlanProgress | None = None  # set while `postures` plans the whole dance
    # The touches whose pairs the IK's distance bound leaves out while a step's key posture is
    # solved: the step's own and those of hands that hold still (a hand leaving a touch keeps clear).
    ik_exempt: tuple[Touch, ...] = ()

    def _report(self, text: str) -> None:
        if self.progress is not None:
            self.progress.step(text)

    # -- one IK problem -----------------------------------------------------------------------
    def solve(self, q_prev: np.ndarray, free: list[str], *, palms: dict[str, tuple[np.ndarray, np.ndarray, float]],
              elbows: dict[str, np.ndarray], min_distance_m: float, reference: np.ndarray | None = None,
              guess: np.ndarray | None = None, exempt_still_pairs: bool = False,
              starts: list[np.ndarray] = ()) -> np.ndarray | None:
        """A posture moving only the `free` arms from q_prev, with each palm in `palms` at its
        torso-frame target (p_TG, inward normal, its tolerance in degrees) and `min_distance_m`
        between every pair of bodies (None: no clearance bound); None if no start converges. With
        `exempt_still_pairs`, where two bodies outside the moving arms are already closer than the
        bound (at rest the hanging arms are 0.5 cm from the hips, which no posture of the other arm
        can change), the bound is retried on the pairs with a moving body.

        Costs: the posture toward `reference` (default q_prev) and the elbows toward `elbows` (torso
        frame). The elbow cost is a preference: a feasible posture is found without it first (from
        `guess`, default the reference, then starts perturbed with a fixed seed, then the arms at
        rest, a start far from the previous posture; with `starts`, the moving arms as in each of
        them instead), then polished with it; if the polish fails, the feasible posture stands."""
        reference = q_prev if reference is None else reference
        moving = sorted(JOINT_NAMES.index(n) for hand in free for n in ARM_JOINTS[hand])
        first = q_prev.copy()
        first[moving] = (reference if guess is None else guess)[moving]
        filters = [False] + ([True] if exempt_still_pairs and min_distance_m is not None
                             and self.still_clearance(q_prev, tuple(free)) < min_distance_m - 1e-3 else [])
        solution = None
        for only_moving in filters:
            feasible, q, _ = self._program(q_prev, moving, palms, {}, min_distance_m, reference, free, only_moving)
            for start_q, given in self._start_postures(first, moving, starts):
                feasible.SetInitialGuess(q, start_q)
                if given and feasible.CheckSatisfiedAtInitialGuess(feasible.GetAllConstraints(), 1e-6):
                    solution = start_q  # a given posture that already meets every bound (SNOPT can stall there)
                    break
                result = Solve(feasible)
                if result.is_success():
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
            if result.is_success():
                return result.GetSolution(q)
        return solution

    def _start_postures(self, first, moving, starts):
        """`solve`'s starts as (posture, given): with `starts`, first with the moving arms as in each
        of them (the usual starts have failed); else first, then perturbed with a fixed seed (the same
        on every run: the plan is reproducible), then the arms at rest (inside the bounds)."""
        if starts:
            for posture in starts:
                start_q = first.copy()
                start_q[moving] = posture[moving]
                yield start_q, True
            return
        rng = np.random.default_rng(0)
        for start in range(STARTS + 1):
            start_q = first.copy()
            if start == STARTS:
                start_q[moving] = np.clip(0.0, self.lower[moving], self.upper[moving])
            elif start:
                start_q[moving] = np.clip(first[moving] + rng.normal(0.0, 0.6, len(moving)),
                                          self.lower[moving], self.upper[moving])
            yield start_q, False

    def _program(self, q_prev, moving, palms, elbows, min_distance_m, reference, hands, only_moving=False):
        """The IK program of `solve` (its MathematicalProgram, decision variables q, the IK object);
        with `only_moving` the distance bound covers only the pairs with a body of the `hands`' arms."""
        context = (self.segment_context(tuple(hands)).Clone() if only_moving else self.diagram.CreateDefaultContext())
        if self.ik_exempt:
            scene_graph = self.adonis.scene_graph
            scene_graph.collision_filter_manager(scene_graph.GetMyMutableContextFromRoot(context)).Apply(
                self.touch_filter(self.ik_exempt))
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        ik = InverseKinematics(self.plant, plant_context, with_joint_limits=False)
        q, prog, torso = ik.q(), ik.get_mutable_prog(), self.adonis.torso_frame()
        touching = {t.hand: t for t in self.ik_exempt if t.hand in palms and t.hand in hands}
        for hand, (p_TG, n_T, normal_tolerance_deg) in palms.items():
            palm = self.adonis.palm_frame(hand)
            if hand in touching:  # near the contact point, its hand pressed in (below)
                ik.AddPointToPointDistanceConstraint(palm, np.zeros(3), torso, p_TG, 0.0, TOUCH_PALM_TOLERANCE_M)
            else:
                tol = self.settings.palm_tolerance_m
                ik.AddPositionConstraint(palm, np.zeros(3), torso, p_TG - tol, p_TG + tol)
            ik.AddAngleBetweenVectorsConstraint(torso, -n_T, palm, np.array([0.0, 0.0, 1.0]), 0.0,
                                                math.radians(normal_tolerance_deg))
        for hand, p_T in elbows.items():
            ik.AddPositionCost(torso, p_T, self.plant.GetBodyByName(f"{hand}_forearm").body_frame(), np.zeros(3),
                               ELBOW_COST * np.eye(3))
        if min_distance_m is not None:
            ik.AddMinimumDistanceLowerBoundConstraint(min_distance_m, 0.04)  # (bound, influence offset)
        # Palm on palm (a clap): the palm centres within PALMS_MEET_M of each other, the palms flat together.
        for a, b in {tuple(sorted((t.hand, t.body.removesuffix("_hand")))) for t in touching.values()
                     if t.body.endswith("_hand")}:
            ik.AddPointToPointDistanceConstraint(self.adonis.palm_frame(a), np.zeros(3), self.adonis.palm_frame(b),
                                                 np.zeros(3), 0.0, PALMS_MEET_M)
        for touch in touching.values():  # the hand pressed into the shape it touches, no deeper into the others
            hand_shape = self.plant.GetCollisionGeometriesForBody(self.plant.GetBodyByName(f"{touch.hand}_hand"))[0]
            for shape in self.plant.GetCollisionGeometriesForBody(self.plant.GetBodyByName(touch.body)):
                upper = -(TOUCH_PRESS_M - 1e-3) if shape == touch.geometry else np.inf
                prog.AddConstraint(DistanceConstraint(self.plant, (hand_shape, shape), plant_context,
                                                      -(TOUCH_PRESS_M + 1e-3), upper), q)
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
        # The touches in force during each step (`PlanGeometry.touches`), for its path.
        self.step_touches: list[tuple[Touch, ...]] = []
        self.step_arrivals: list[tuple[Touch, ...]] = []  # the touches each step makes
        held: dict[str, tuple[int, np.ndarray, np.ndarray, str]] = {}  # hand -> (subtask index, p_TG, n_T, landmark)
        touching: dict[str, Touch] = {}  # hand -> the touch it holds
        for k, s in enumerate(self.task.subtasks):
            self._report(f"subtask {s.id}: key posture")
            q = self._key_posture(k, s, q, out, held, touching)
            out.append(q)
        self.touches, self.ik_exempt = (), ()
        return out

    def _key_posture(self, k: int, s: Subtask, q: np.ndarray, out: list[np.ndarray], held: dict,
                     touching: dict[str, Touch]) -> np.ndarray:
        """Subtask k's key posture from q (`key_postures`); `held` and `touching` are updated to it."""
        arrivals = {}
        for hand, goal in s.hand_goals():
            if goal.touch:
                try:
                    arrivals[hand] = self.touch_of(q, hand, goal)[0]
                except ValueError as e:
                    raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                    f"the {hand} palm cannot touch {goal.touch} there: {e}; move the target onto "
                                    f"the {goal.touch}") from None
        moved = {hand for hand, _ in s.hand_goals()}
        self.touches = (*touching.values(), *arrivals.values())
        self.ik_exempt = (*(t for hand, t in touching.items() if hand not in moved), *arrivals.values())
        self.step_touches.append(self.touches)
        self.step_arrivals.append(tuple(arrivals.values()))
        for hand in moved:
            touching.pop(hand, None)
        touching.update(arrivals)
        return self._posture_of(k, s, q, out, held)

    def _posture_of(self, k: int, s: Subtask, q: np.ndarray, out: list[np.ndarray], held: dict) -> np.ndarray:
        """The key posture of subtask k (its goals, gaze and oscillation) from q, the postures so far in `out`."""
        q_before = q
        for hand, goal in s.hand_goals():
            if goal.kind == "joint_posture":
                q = positions_from_mapping(goal.joints_deg, degrees=True, base=q)
                held.pop(hand, None)
        goals = {hand: goal for hand, goal in s.hand_goals() if goal.kind == "cartesian"}
        if s.oscillation is not None:
            return self._rhythm(k, s, q, goals, q_before)
        # A gaze at a fixed place turns the head first, so the arms reach with it where it will
        # be (a target on the head moves with it); a gaze at a palm once the palm's place is known.
        q = self._looking(k, s, q, at_palm=False)
        if not goals:
            return self._looking(k, s, q, at_palm=True)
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
        if q_new is None and len(goals) == 2:
            q_new = self._one_hand_then_the_other(q, palms, elbows, out)
        if q_new is None:  # from the arms' earlier key postures (a clap danced again)
            q_new = self.solve(q, list(goals), palms=palms, elbows=elbows, min_distance_m=self.settings.min_distance_m,
                               exempt_still_pairs=True, starts=out[::-1])
        if q_new is None:  # the last resort: from arm postures drawn across the joints' whole range
            q_new = self.solve(q, list(goals), palms=palms, elbows=elbows, min_distance_m=self.settings.min_distance_m,
                               exempt_still_pairs=True, starts=self._wide_starts())
        if q_new is None:
            targets = " and ".join(f"the {hand} palm at {goal.landmark} + {list(goal.offset_T_m)}"
                                   for hand, goal in goals.items())
            cause, advice = self._refusal_cause(q, palms), "move the target"
            if len(goals) == 1 and other in held and f"{other}_" in cause:
                # The resting hand is in the way: where it rests came from an earlier step's plan.
                rested = self.task.where(held[other][0], goal=True)
                cause += (f"; the {other} arm is where {rested} put it, and no posture of both arms keeps the "
                          f"{other} palm there and makes room")
                advice = f"move this target or the one of {rested}"
            raise TaskError(self.dance_path, self.task.where(k, goal=True),
                            f"no posture puts {targets} facing its target's way: {cause}; "
                            f"{advice}, or give a posture file (postures_path)")
        for hand, goal in goals.items():
            held[hand] = (k, *palms[hand], goal.landmark)
        return self._looking(k, s, q_new, at_palm=True)

    def _wide_starts(self) -> list[np.ndarray]:
        """`WIDE_STARTS` postures drawn uniformly within the joint bounds with a fixed seed (the same
        on every run): the starts of a goal the starts near the previous posture miss (a flat clap
        from the hands on the hips, its forearms parted by the wrists bent back)."""
        rng = np.random.default_rng(0)
        lower, upper = self.joint_bounds()
        return [rng.uniform(lower, upper) for _ in range(WIDE_STARTS)]

    def _looking(self, k: int, s: Subtask, q: np.ndarray, at_palm: bool | None = None) -> np.ndarray:
        """q with the neck turned toward subtask k's gaze (module docstring); q itself without one,
        or when `at_palm` is given and says otherwise of the gaze's target."""
        if s.gaze is None or (at_palm is not None and at_palm != (s.gaze.at in GAZE_PALMS)):
            return q
        clearance = min(self.clearance(q), self.settings.min_distance_m)
        for cone_deg in GAZE_CONES_DEG:
            turned = self._gaze_posture(q, s.gaze, cone_deg)
            if turned is not None and self.clearance(turned) >= clearance - 1e-4:
                return turned
        raise TaskError(self.dance_path, self.task.where(k, goal=True),
                        f"the head cannot turn toward {s.gaze.at} within {GAZE_CONES_DEG[-1]:g} deg without "
                        f"bringing {self.closest_pair(q)[1]} closer: look at another target")

    def _gaze_posture(self, q: np.ndarray, gaze: Gaze, cone_deg: float) -> np.ndarray | None:
        """q with only the neck moved so that the eyes look at the gaze's target within `cone_deg`
        (Drake's gaze constraint), the smallest weighted turn; None if none converges."""
        ik = InverseKinematics(self.plant, with_joint_limits=False)
        q_var, prog = ik.q(), ik.get_mutable_prog()
        if gaze.at in GAZE_PALMS:
            target, p_BT = self.adonis.palm_frame(gaze.at.removesuffix("_palm")), np.zeros(3)
        else:
            target = self.adonis.torso_frame()
            p_BT = self.target_T(q, Goal(kind="cartesian", landmark=gaze.at, offset_T_m=list(gaze.offset_T_m)))
        ik.AddGazeTargetConstraint(self.plant.GetFrameByName("eyes"), np.zeros(3), np.array([1.0, 0.0, 0.0]),
                                   target, p_BT, math.radians(cone_deg))
        neck = [JOINT_NAMES.index(n) for n in NECK_JOINTS]
        lower, upper = self.joint_bounds()
        for i in range(NUM_DOF):
            bounds = (lower[i], upper[i]) if i in neck else (q[i], q[i])
            prog.AddBoundingBoxConstraint(*bounds, q_var[i])
        upright = q[neck] * np.array([1.0, 0.0, 1.0])
        prog.AddQuadraticErrorCost(np.diag(NECK_TURN_COST), upright, q_var[neck])
        prog.SetInitialGuess(q_var, np.clip(q, lower, upper))
        result = Solve(prog)
        return result.GetSolution(q_var) if result.is_success() else None

    def _one_hand_then_the_other(self, q_prev: np.ndarray, palms: dict, elbows: dict,
                                 out: list[np.ndarray]) -> np.ndarray | None:
        """Two reaches together that the joint problem did not solve from its starts, planned as the
        two steps one after the other would be (in either order): one hand's own solution, then the
        other hand's with the first held (from its starts, else, as a step of its own would be, from
        the arms' earlier key postures `out`: both palms from a flat clap to the hips), else both arms
        re-solved toward the first's posture from where the step began (as when a resting hand makes
        room). Both goals hold there. None if neither order finds one."""
        minimum = self.settings.min_distance_m
        for first, second in (HANDS, HANDS[::-1]):
            alone = self.solve(q_prev, [first], palms={first: palms[first]}, elbows={first: elbows[first]},
                               min_distance_m=minimum, exempt_still_pairs=True)
            if alone is None:
                continue
            both = None
            for starts in ((), out[::-1]):
                both = both if both is not None else self.solve(
                    alone, [second], palms={second: palms[second]}, elbows={second: elbows[second]},
                    min_distance_m=minimum, exempt_still_pairs=True, starts=starts)
            if both is None:
                both = self.solve(alone, list(HANDS), palms=palms, elbows=elbows, min_distance_m=minimum,
                                  guess=q_prev)
            if both is not None:
                return both
        return None

    def _refusal_cause(self, q_prev: np.ndarray, palms: dict[str, tuple[np.ndarray, np.ndarray, float]]) -> str:
        """Why no posture reaches the palms' targets (reach is checked before planning): the same
        problem solved again without the clearance bound, then also without the palms' direction;
        the first that succeeds names the constraint that was in the way."""
        free, minimum = list(palms), self.settings.min_distance_m
        loose = self.solve(q_prev, free, palms=palms, elbows={}, min_distance_m=None)
        if loose is not None:
            distance, pair = self.closest_pair(loose)
            return (f"the nearest posture that puts the palm there brings {pair} to {distance * 100:.1f} cm apart, "
                    f"and {minimum * 100:g} cm between every pair of body parts is required")
        turned = {hand: (p_TG, n_T, 180.0) for hand, (p_TG, n_T, _) in palms.items()}
        loose = self.solve(q_prev, free, palms=turned, elbows={}, min_distance_m=None)
        if loose is not None:
            off = max(self.palm_direction_error_deg(loose, hand, n_T) for hand, (_, n_T, _) in palms.items())
            tolerance = max(tolerance for _, _, tolerance in palms.values())
            return (f"inside the joint limits the palm can be there only turned {off:.0f} deg from its target's "
                    f"way (within {tolerance:g} deg required)")
        return (f"no posture {LIMIT_MARGIN_DEG:g} deg inside the joint limits (wrist flexion within "
                f"{WRIST_FLEXION_MAX_DEG:g} deg) puts the palm there")

    def _path_refusal(self, q_prev: np.ndarray, q: np.ndarray) -> str:
        """What is wrong with the direct spline from q_prev to q, which no detour mended: the closest
        two bodies come along it, and any joint it takes closer than `LIMIT_SLACK_DEG` to a limit."""
        path = segment_spline(q_prev, q, [])
        samples = [(f, path.value(f).ravel()) for f in np.linspace(0.0, 1.0, PATH_SAMPLES)]
        distance, pair, at = min((*self.closest_pair(x), f) for f, x in samples)
        causes = [f"the direct spline brings {pair} to {distance * 100:.1f} cm apart at {at:.0%} of the step "
                  f"(at least {self.settings.path_clearance_m * 100:g} cm required)"]
        lower, upper = self._spline_limits
        past = {}  # joint -> deg past its bound
        for _, x in samples:
            for i in np.flatnonzero((x < lower) | (x > upper)):
                past[JOINT_NAMES[i]] = max(past.get(JOINT_NAMES[i], 0.0),
                                           math.degrees(max(lower[i] - x[i], x[i] - upper[i])))
        causes += [f"it takes {name} {angle:.1f} deg past its limit less {LIMIT_SLACK_DEG:g} deg"
                   for name, angle in sorted(past.items())]
        return "; ".join(causes)

    def _rhythm(self, k: int, s: Subtask, q_start: np.ndarray, goals: dict[str, Goal],
                q_before: np.ndarray) -> np.ndarray:
        """Samples of an oscillating subtask (`RHYTHM_SAMPLES_PER_CYCLE` a cycle): the oscillation's
        joints on their course from q_start (its centres named applied to q_before, the posture the
        step begins in), each hand with a Cartesian goal kept on it by IK (its arm re-solved at
        every sample, nearest the last: no elbow preference, whose pull made the next sample's
        problem fail to converge; the bound on the pairs of the IK's arms, the swinging arm judged
        below). Stored in `self.rhythms[k]` as (fraction, posture); returns the last."""
        osc = s.oscillation
        index = {name: JOINT_NAMES.index(name) for name in osc.amplitudes_deg}
        start = {name: float(q_start[i]) for name, i in index.items()}
        for name, amplitude in osc.amplitudes_deg.items():  # about the centre named, else where it begins
            named = name in osc.centers_deg
            centre = osc.centers_deg[name] if named else math.degrees(start[name])
            lo, hi = (math.degrees(b[index[name]]) for b in (self.adonis.position_lower_limits(),
                                                              self.adonis.position_upper_limits()))
            if centre - amplitude < lo - 1e-9 or centre + amplitude > hi + 1e-9:
                about = "its centre" if named else "where the step begins"
                raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                f"amplitudes_deg.{name}: it oscillates about {centre:.1f} deg ({about}) +- "
                                f"{amplitude:g} deg, which leaves its limits [{lo:g}, {hi:g}] deg: reduce the "
                                f"amplitude or name a centre (centers_deg)")
        for hand, goal in goals.items():
            p_WP = self.palm_W(q_start, hand)
            p_WG = self.target_W(q_start, goal)
            allowed = 2 * self.settings.palm_tolerance_m
            if goal.touch:  # kept touching: the palm near the contact point, as the IK puts it
                X_WT = self.adonis.torso_frame().CalcPoseInWorld(self._plant_context)
                p_WG = X_WT.multiply(self.palm_targets(q_start, {hand: goal})[hand][0])
                allowed += TOUCH_PALM_TOLERANCE_M
            if np.linalg.norm(p_WP - p_WG) > allowed:
                raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                f"an oscillation keeps the hands where they are, but the {hand} palm starts "
                                f"{np.linalg.norm(p_WP - p_WG) * 100:.1f} cm from {goal.landmark} + offset: "
                                f"reach it in an earlier step")
        n = osc.cycles * RHYTHM_SAMPLES_PER_CYCLE
        # The swinging arms (and the held ones) keep the paths' clearance, or what they had when the
        # step began (not at a named centre, which may put the hand into the body).
        swinging = tuple(h for h in HANDS if h in goals or any(name.startswith(f"{h}_") for name in index)) or None
        required = min(self.settings.path_clearance_m, self.clearance(q_before, swinging) - 1e-3)
        samples, q = [], q_start
        held_touches = tuple(t for t in self.touches if t.hand not in goals)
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
                        reference=q_j, guess=guess, exempt_still_pairs=True)
                if solved is None:
                    raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                    f"no posture keeps the {' and '.join(goals)} palm(s) on their goals at "
                                    f"{fraction:.0%} of the oscillation of subtask {s.id}, with "
                                    f"{self.settings.min_distance_m * 100:g} cm between every pair of body parts; "
                                    f"reduce its amplitudes")
                q_j = solved
            if s.gaze is not None:  # toward the gaze over the onset ramp, then with it
                neck = [JOINT_NAMES.index(n) for n in NECK_JOINTS]
                looking = self._looking(k, s, q_j)
                q_j[neck] = q_start[neck] + osc.onset(fraction * osc.duration_s) * (looking[neck] - q_start[neck])
            # A touch kept on a body that moves against the torso (the hips, as the trunk circles
            # over them) is where this sample puts it: the pair may meet there, not where it began.
            self.touches = (*held_touches, *(self.touch_of(q_j, hand, goal)[0] for hand, goal in goals.items()
                                             if goal.touch))
            if self.clearance(q_j, swinging) < required:
                distance, pair = self.closest_pair(q_j)
                if set(pair.split(" vs ")) in [{f"{t.hand}_hand", t.body} for t in self.touches]:
                    what = (f"presses {pair.replace(' vs ', ' and ')}, which touch, {-distance * 1e3:.1f} mm into "
                            f"each other (at most {(TOUCH_PRESS_M + 2e-3) * 1e3:g} mm: the touch's press and 2 mm)")
                else:
                    what = f"brings {pair} to {distance * 100:.1f} cm apart (at least {required * 100:.1f} cm required)"
                raise TaskError(self.dance_path, self.task.where(k, goal=True),
                                f"at {fraction:.0%} of the oscillation of subtask {s.id} it {what}: reduce its "
                                f"amplitudes or name centres (centers_deg) away from the body")
            samples.append((fraction, q_j))
            q = q_j
        self.touches = self.step_touches[k]  # the step's own again
        self.rhythms[k] = samples[:-1]
        return samples[-1][1]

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

    def _touch_vias(self, k: int, q_prev: np.ndarray, q: np.ndarray) -> list[tuple[float, np.ndarray]] | None:
        """Vias of a step that leaves or makes touches (`vias_between_touches`): by way of the posture
        with each leaving palm `TOUCH_APPROACH_M` out along its surface's normal, and the one with each
        arriving palm so far out; None if there is no clear way between them."""
        s = self.task.subtasks[k]
        moved = {hand for hand, _ in s.hand_goals()}
        leaving = [t for t in self.step_touches[k] if t.hand in moved and t not in self.step_arrivals[k]]
        q_leave = self._backed_out(q_prev, leaving) if leaving else q_prev
        q_out = self._backed_out(q, self.step_arrivals[k]) if self.step_arrivals[k] else q
        if q_leave is None or q_out is None:
            return None
        return vias_between_touches(self, q_prev, q_leave, q_out, q)

    def _leaves_or_makes_touches(self, k: int) -> bool:
        moved = {hand for hand, _ in self.task.subtasks[k].hand_goals()}
        return bool(self.step_arrivals[k]) or any(t.hand in moved for t in self.step_touches[k])

    def _backed_out(self, q: np.ndarray, touches) -> np.ndarray | None:
        """q with each touching palm `TOUCH_APPROACH_M` out along its surface's normal (the arm nearest
        q, every pair but the touches' 1 cm apart), or None."""
        torso = self.adonis.torso_frame()
        self.plant.SetPositions(self._plant_context, q)
        palms = {}
        for t in touches:
            X_TP = self.adonis.palm_frame(t.hand).CalcPose(self._plant_context, torso)
            palms[t.hand] = (X_TP.translation() + TOUCH_APPROACH_M * t.n_T, -X_TP.rotation().col(2),
                             self.settings.palm_normal_tolerance_deg)
        return self.solve(q, list(palms), palms=palms, elbows={}, min_distance_m=self.settings.min_distance_m,
                          exempt_still_pairs=True)

    def postures(self) -> PosturePlan:
        """Key and via postures of the whole dance, as the posture file's type (with progress)."""
        with PlanProgress(f"key postures of {self.dance_path or 'the dance'}", 2 * len(self.task.subtasks)) as progress:
            self.progress = progress
            return self._postures()

    def _postures(self) -> PosturePlan:
        keys = self.key_postures()
        out, q_prev = [], np.zeros(NUM_DOF)
        for k, (s, q) in enumerate(zip(self.task.subtasks, keys, strict=True)):
            self._report(f"subtask {s.id}: path")
            if k in self.rhythms:
                rhythm = [ViaPosture(fraction=round(f, 6), joints_deg=degrees_by_joint(v),
                                     note="a sample of the oscillation, held goals kept by IK")
                          for f, v in self.rhythms[k]]
                out.append(KeyPosture(subtask=s.id, note="the last sample of the oscillation",
                                      joints_deg=degrees_by_joint(q), timed=True, vias=rhythm))
                q_prev = q
                continue
            # The touches in force; the IK of any posture on the way leaves out those of the hands that hold still.
            moved = {hand for hand, _ in s.hand_goals()}
            self.touches = self.step_touches[k]
            self.ik_exempt = tuple(t for t in self.touches if t.hand not in moved)
            vias = self._touch_vias(k, q_prev, q) if self._leaves_or_makes_touches(k) else via_postures(self, q_prev, q)
            self.touches, self.ik_exempt = (), ()
            if vias is None:
                raise TaskError(self.dance_path, self.task.where(k),
                                f"no collision-free path to the step's goal was found: {self._path_refusal(q_prev, q)}")
            note = ("the dance's joint goal; other joints hold" if s.goal.kind == "joint_posture" else
                    f"IK: palm on {s.goal.landmark} + offset, facing its way within "
                    f"{self.settings.palm_normal_tolerance_deg:g} deg, >= {self.settings.min_distance_m * 100:g} cm "
                    "between unjoined bodies, elbow toward its natural place")
            out.append(KeyPosture(subtask=s.id, note=note, joints_deg=degrees_by_joint(q),
                                  vias=[ViaPosture(fraction=round(f, 4), joints_deg=degrees_by_joint(v),
                                                   note="a sample of the collision-free path "
                                                   "(KinematicTrajectoryOptimization)")
                                        for f, v in vias]))
            q_prev = q
        return PosturePlan(source="adonis_drake.planning.ik_postures", postures=out)


PLAN_KIND = "ik_postures"  # the plan store's name for this planner's plans


def cache_key(task: Task, settings: Settings) -> str:
    """The plan store's key of this dance's plan: the dance's subtasks (ids, hands, goals; not their
    durations or wording: the plan is in fractions of each subtask's time), the model file, the
    settings and the source of this planner and of the trajectory it checks (a changed planner or
    spline never reuses an older plan); the store adds the solvers' versions."""
    subtasks = [{"id": s.id, "hand": s.hand, "goal": asdict(s.goal),
                 **({"other_goal": asdict(s.other_goal)} if s.other_goal else {}),
                 **({"oscillation": asdict(s.oscillation)} if s.oscillation else {}),
                 **({"gaze": asdict(s.gaze)} if s.gaze else {})} for s in task.subtasks]
    return plan_store.plan_key(PLAN_KIND, {
        "subtasks": subtasks, "settings": asdict(settings),
        "model": hashlib.sha256(MODEL_PATH.read_bytes()).hexdigest(),
        "planner": plan_store.sources_sha256(plan_geometry.__file__, collision_free_paths.__file__,
                                             key_postures.__file__, __file__, tasks_schema.__file__)})


def plan_postures(task: Task, *, dance_path: pathlib.Path | str | None = None, settings: Settings = Settings(),
                  cache_dir: pathlib.Path | None = plan_store.CACHE_DIR) -> PosturePlan:
    """The dance's key postures by IK. The same dance, model, settings and solvers give the same plan,
    read from the plan store after the first time (`plan_store`). `dance_path` names the dance in
    errors (a goal no collision-free posture reaches) and in the progress lines."""
    return plan_store.stored_postures(
        PLAN_KIND, cache_key(task, settings),
        lambda: IkPlanner(task, settings, dance_path=dance_path).postures(), cache_dir=cache_dir)
