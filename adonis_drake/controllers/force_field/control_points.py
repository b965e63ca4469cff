"""The force field's control points: derived from the key postures, or read from a file; the plan
resolved in the world.

A two-hand subtask (co-activation) has points for both hands, passed in lock-step. An oscillating
subtask is not a list of points: its EPs follow the plan's rhythm (`Rhythm`), so it needs the
plan's postures (the IK plan or a posture file), not a control-point file.

Each subtask's control points are the EPs its moving hand's basis fields pass through, in order;
the last is the subtask's goal. By default they come from the same key and via postures the
joint-torque controller tracks (`control_points_from_postures`): the palm of every via posture,
then the goal, each with the moving arm's humeral rotation and wrist set-points of that posture, so
both controllers share one source of geometry. Points are resolved to the world frame at the
neutral posture (the waist and neck are servoed there), so the plan is a list of fixed world points
per subtask.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import dataclasses
import math
import pathlib
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.trajectories import PiecewisePolynomial

from adonis_drake.controllers.force_field.law import PalmTarget
from adonis_drake.controllers.servos import JOINT_TYPES
from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, Adonis, make_adonis_diagram, positions_from_mapping
from adonis_drake.planning.key_postures import JointTorquePostures, minimum_jerk_fraction, subtask_trajectory
from adonis_drake.tasks import Task, TaskError, load_yaml_typed
from adonis_drake.tasks.yaml_loading import is_finite_number, required


@dataclass
class ControlPoint:
    """One control point (basis field EP) of a subtask."""

    # "goal": the subtask's goal (landmark + offset, or the palm of the goal posture by forward
    # kinematics); "torso": the point p_T_m given here, in the torso frame (m).
    kind: str = "goal"
    p_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    note: str = ""
    # Set-points (degrees, by joint type, e.g. shoulder_rotation) of the moving arm's servoed
    # joints from this point on; the arm keeps them until they are set again.
    arm_servo_deg: dict[str, float] = field(default_factory=dict)
    # The EP of a field at the moving arm's elbow, torso frame (m), toward which the elbow is pulled
    # by the same law while the palm goes to this point; empty: no field at the elbow.
    elbow_p_T_m: list[float] = field(default_factory=list)
    # Orientation mode: the palm's orientation from this point on. Its normal as a word ("down" or
    # "up" in the world; "toward_body": into the trunk's surface nearest the point) or as a vector
    # in the torso frame (palm_normal_T), optionally with the thumb's direction (torso frame).
    # Neither: the orientation in force stays (the subtask's latest, else the one the palm holds).
    palm_normal: str = ""
    palm_normal_T: list[float] = field(default_factory=list)
    thumb_T: list[float] = field(default_factory=list)

    def has_palm_target(self) -> bool:
        """Whether this point names a palm orientation."""
        return bool(self.palm_normal or self.palm_normal_T or self.thumb_T)


@dataclass
class SubtaskControlPoints:
    """The control points of one subtask, in order; the last is the subtask's goal."""

    subtask: int = required(0)
    points: list[ControlPoint] = required(default_factory=list)
    # A two-hand subtask (co-activation): the other hand's points, as many, passed in lock-step
    # with these (each switch waits for both hands).
    other_points: list[ControlPoint] = field(default_factory=list)


@dataclass
class ForceFieldControlPoints:
    """The control-point file of the force-field controller."""

    source: str = ""
    not_applicable: list[int] = field(default_factory=list)  # subtasks the field cannot do
    not_applicable_reason: str = ""
    subtasks: list[SubtaskControlPoints] = field(default_factory=list)


@dataclass
class FieldSubtask:
    """One applicable subtask of the force-field plan."""

    id: int
    hand: str
    points_W: list[np.ndarray]  # control points in the world frame, the last is the goal
    notes: list[str]
    # Per point: the moving arm's servo set-points in force from it on, {joint index: rad} (the
    # latest set at this point or an earlier one of the subtask).
    servo_targets: list[dict[int, float]] = field(default_factory=list)
    # Per point: the elbow's EP in the world frame, or None (no field at the elbow).
    elbow_points_W: list[np.ndarray | None] = field(default_factory=list)
    # Per point: the palm orientation it names (world frame), or None (the one in force stays).
    palm_targets_W: list[PalmTarget | None] = field(default_factory=list)
    # A two-hand subtask: the other hand's points (a FieldSubtask of that hand), in lock-step.
    other: "FieldSubtask | None" = None
    # An oscillating subtask: the EPs and servo set-points follow the plan's rhythm (points_W is
    # then where each palm ends).
    rhythm: "Rhythm | None" = None
    # The plan's intermediate points for this hand (world frame; None for an oscillation): the
    # via-point bound's vias, whether the EPs pass them as points or follow the path through them.
    via_points_W: list[np.ndarray] | None = None
    # The dance's sequencing of this subtask (schema.Subtask): move on by "goal" or by "time"
    # (after duration_s), a point's timeout (0: the controller's).
    move_on: str = "goal"
    duration_s: float = 0.0
    timeout_s: float = 0.0

    def tracks(self) -> list["FieldSubtask"]:
        """This hand's points and, in a two-hand subtask, the other's."""
        return [self] if self.other is None else [self, self.other]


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


@dataclass
class ForceFieldPlan:
    """What the controller executes: the applicable subtasks and their control points."""

    subtasks: list[FieldSubtask]
    not_applicable: list[int]
    hold_W: dict[str, np.ndarray]  # where each palm is held before it first moves (the start pose)
    # How each palm is turned before it first moves (the start pose): its normal and thumb.
    hold_turn_W: dict[str, PalmTarget] = field(default_factory=dict)


# The arm joints the field's servos hold at the plan's angles on the way (the humeral rotation sets
# the elbow's swivel, which the hand force cannot; the wrists set the hand's orientation).
SERVOED_ARM_JOINTS = ("shoulder_rotation", "wrist_pronation", "wrist_flexion", "wrist_deviation")
# A joint-space subtask whose wrist moves less than this only turns the hand: nothing for a field
# on the palm's position to do (the paper's '*' for the force-driven controller in 3-4). The wrist,
# not the palm: the palm centre sits on the skin, off the forearm's axis, and moves as the hand turns.
ORIENTATION_ONLY_M = 0.02
# Orientation mode: the largest turn of the palm between two derived control points, deg.
MAX_TURN_DEG = 60.0
# The palm-normal words of a control point.
PALM_NORMAL_WORDS = ("down", "up", "toward_body")
# A thumb direction closer than this to the palm normal (or its opposite) names no orientation.
THUMB_MIN_ANGLE_DEG = 10.0
# The bodies "toward_body" may face: the trunk, head and pelvis (with the legs), not an arm.
TRUNK_BODIES = ("pelvis", "torso", "head")


def control_points_from_postures(task: Task, postures: JointTorquePostures, adonis: Adonis, *,
                                 orientation: bool = False) -> ForceFieldControlPoints:
    """Control points from key postures: per subtask, the palm of each via posture (torso frame),
    then the goal; each point carries the moving arm's servo set-points of its posture (joint-space
    subtasks only the humeral rotation: their wrist angles are an orientation goal, which the
    paper's field does not control). With `orientation` (orientation mode) every point also
    carries its posture's palm normal and thumb (the goal's palm-normal word where the dance names
    one), the forearm's rotation is left to the rotational fields (the humeral rotation and the
    wrist's flexion and deviation keep their set-points), and the subtasks that only turn the palm
    are danced."""
    plant, torso = adonis.plant, adonis.torso_frame()
    context = plant.CreateDefaultContext()

    def palm_T(q: np.ndarray, hand: str) -> np.ndarray:
        plant.SetPositions(context, q)
        return adonis.palm_frame(hand).CalcPose(context, torso).translation()

    def elbow_T(q: np.ndarray, hand: str) -> list[float]:
        plant.SetPositions(context, q)
        p_T = plant.GetBodyByName(f"{hand}_forearm").body_frame().CalcPose(context, torso).translation()
        return [round(float(x), 4) for x in p_T]

    def wrist_T(q: np.ndarray, hand: str) -> np.ndarray:
        plant.SetPositions(context, q)
        return plant.GetBodyByName(f"{hand}_hand").body_frame().CalcPose(context, torso).translation()

    def servo_deg(q: np.ndarray, hand: str, joint_goal: bool) -> dict[str, float]:
        if orientation:
            names = [n for n in SERVOED_ARM_JOINTS if n != "wrist_pronation"]
        else:
            names = SERVOED_ARM_JOINTS[:1] if joint_goal else SERVOED_ARM_JOINTS
        return {n: round(math.degrees(q[JOINT_NAMES.index(f"{hand}_{n}")]), 1) for n in names}

    def palm_R_T(q: np.ndarray, hand: str) -> np.ndarray:
        plant.SetPositions(context, q)
        return adonis.palm_frame(hand).CalcPose(context, torso).rotation().matrix()

    def palm_fields(q: np.ndarray, hand: str, word: str = "") -> dict:
        """The posture's palm normal (or the dance's word for it) and thumb, torso frame."""
        if not orientation:
            return {}
        R_TP = palm_R_T(q, hand)
        normal = {"palm_normal": word} if word else {"palm_normal_T": [round(float(x), 4) for x in R_TP[:, 2]]}
        return {**normal, "thumb_T": [round(float(x), 4) for x in R_TP[:, 0]]}

    def hand_points(knots, hand: str, goal) -> list[ControlPoint]:
        joint_goal = goal.kind == "joint_posture"
        points = []
        for fraction, q_via in knots[1:-1]:
            points.append(ControlPoint(kind="torso", p_T_m=[round(float(x), 4) for x in palm_T(q_via, hand)],
                                       note=f"palm of the plan's posture at {fraction:.4g} of the subtask",
                                       arm_servo_deg=servo_deg(q_via, hand, joint_goal),
                                       elbow_p_T_m=elbow_T(q_via, hand), **palm_fields(q_via, hand)))
        q_goal = knots[-1][1]
        points.append(ControlPoint(kind="goal", note="the dance's goal",
                                   arm_servo_deg=servo_deg(q_goal, hand, joint_goal), elbow_p_T_m=elbow_T(q_goal, hand),
                                   **palm_fields(q_goal, hand, goal.palm_normal if joint_goal else "")))
        return points

    out, not_applicable, q_prev = [], [], np.zeros(NUM_DOF)
    for s in task.subtasks:
        key = postures.key_posture(s.id)
        q_goal = positions_from_mapping(key.joints_deg, degrees=True)
        joint_goal = s.goal.kind == "joint_posture"
        if (joint_goal and not orientation and s.oscillation is None and s.other_goal is None
                and np.linalg.norm(wrist_T(q_goal, s.hand) - wrist_T(q_prev, s.hand)) < ORIENTATION_ONLY_M):
            not_applicable.append(s.id)
        else:
            knots = [(0.0, q_prev), *((via.fraction, positions_from_mapping(via.joints_deg, degrees=True))
                                      for via in key.vias), (1.0, q_goal)]
            if key.timed:  # an oscillation: its EPs follow the plan's rhythm (make_force_field_plan)
                knots = [knots[0], knots[-1]]
            elif orientation:
                knots = split_large_turns(knots, [lambda q, hand=hand: palm_R_T(q, hand) for hand, _ in s.hand_goals()])
            goals = s.hand_goals()
            out.append(SubtaskControlPoints(subtask=s.id, points=hand_points(knots, *goals[0]),
                                            other_points=hand_points(knots, *goals[1]) if len(goals) > 1 else []))
        q_prev = q_goal
    return ForceFieldControlPoints(
        source=f"derived from the key postures ({postures.source})", not_applicable=not_applicable,
        not_applicable_reason="the subtask only turns the palm: a field on the palm's position cannot express it "
        "(the paper marks these subtasks '*' for the force-driven controller)", subtasks=out)


def split_large_turns(knots: list[tuple[float, np.ndarray]], palm_Rs, depth: int = 3) -> list[tuple[float, np.ndarray]]:
    """The plan's knots (fraction of the subtask, posture), with postures of the plan's own path
    (the minimum-jerk trajectory through them, as the joint-torque controller runs it) inserted
    halfway wherever a moving palm (rotations `palm_R(q)` of `palm_Rs`) turns more than MAX_TURN_DEG
    from one to the next: a rotational basis turns the shortest way, which for a near half turn is
    either way (and one way runs the forearm into its pronation limit), so it is given the plan's
    way point by point."""
    path = subtask_trajectory([f for f, _ in knots], np.column_stack([q for _, q in knots]), "minimum_jerk")

    def turn_deg(q_a, q_b) -> float:
        return max(math.degrees(RotationMatrix(palm_R(q_b) @ palm_R(q_a).T).ToAngleAxis().angle())
                   for palm_R in palm_Rs)

    def halves(a, b, levels):
        if levels == 0 or turn_deg(a[1], b[1]) <= MAX_TURN_DEG:
            return [b]
        mid = 0.5 * (a[0] + b[0])
        m = (mid, np.asarray(path.value(mid)).ravel())
        return halves(a, m, levels - 1) + halves(m, b, levels - 1)

    out = [knots[0]]
    for a, b in zip(knots, knots[1:], strict=False):
        out += halves(a, b, depth)
    return out


def _is_vector(values: list) -> bool:
    return len(values) == 3 and all(map(is_finite_number, values))


def check_palm_fields(cp: ControlPoint, path, where: str) -> None:
    """A control point's palm orientation: a known word or a nonzero vector (not both), and a
    thumb only with a normal, nonzero; TaskError naming the field otherwise."""
    if cp.palm_normal and cp.palm_normal not in PALM_NORMAL_WORDS:
        raise TaskError(path, f"{where}.palm_normal",
                        f"unknown palm normal {cp.palm_normal!r}; expected one of {PALM_NORMAL_WORDS} or a vector "
                        "in palm_normal_T")
    if cp.palm_normal and cp.palm_normal_T:
        raise TaskError(path, f"{where}.palm_normal_T", "give the palm normal as a word or as a vector, not both")
    for name in ("palm_normal_T", "thumb_T"):
        values = getattr(cp, name)
        if values and not (_is_vector(values) and np.linalg.norm(values) > 1e-6):
            raise TaskError(path, f"{where}.{name}", f"expected a nonzero vector of 3 finite numbers (torso frame), "
                            f"got {values!r}")
    if cp.thumb_T and not (cp.palm_normal or cp.palm_normal_T):
        raise TaskError(path, f"{where}.thumb_T",
                        "a thumb direction needs a palm normal (palm_normal or palm_normal_T)")


def inward_trunk_normal_W(points_W: list[np.ndarray]) -> list[np.ndarray]:
    """Per point, the unit vector into the trunk's surface nearest it (the negative signed-distance
    gradient, by SceneGraph, at the neutral posture): "toward_body"."""
    diagram, adonis = make_adonis_diagram()
    context = diagram.CreateDefaultContext()
    plant = adonis.plant
    ids = {g for name in TRUNK_BODIES for g in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name))}
    query = adonis.scene_graph.get_query_output_port().Eval(adonis.scene_graph.GetMyContextFromRoot(context))
    out = []
    for p_W in points_W:
        nearest = min((d for d in query.ComputeSignedDistanceToPoint(p_W, np.inf) if d.id_G in ids),
                      key=lambda d: d.distance)
        grad = np.asarray(nearest.grad_W).ravel()
        out.append(-grad / np.linalg.norm(grad))
    return out


def load_control_points(path: pathlib.Path | str) -> ForceFieldControlPoints:
    """Loads and checks the control-point file (kinds, sizes, finite numbers)."""
    points = load_yaml_typed(path, ForceFieldControlPoints)
    for k, sub in enumerate(points.subtasks):
        if not sub.points:
            raise TaskError(path, f"subtasks[{k}].points", "expected at least one control point")
        for j, cp in enumerate(sub.points):
            where = f"subtasks[{k}].points[{j}]"
            if cp.kind not in ("goal", "torso"):
                raise TaskError(path, f"{where}.kind", f"unknown kind {cp.kind!r}; expected 'goal' or 'torso'")
            if not _is_vector(cp.p_T_m):
                raise TaskError(path, f"{where}.p_T_m", f"expected 3 finite numbers (m), got {cp.p_T_m!r}")
            if cp.elbow_p_T_m and not _is_vector(cp.elbow_p_T_m):
                raise TaskError(path, f"{where}.elbow_p_T_m",
                                f"expected 3 finite numbers (m) or nothing, got {cp.elbow_p_T_m!r}")
            check_palm_fields(cp, path, where)
        if sub.points[-1].kind != "goal":
            raise TaskError(path, f"subtasks[{k}].points", "the last control point must be the goal (kind: goal)")
    return points


def resolve_palm_targets(sub: SubtaskControlPoints, points_W: list[np.ndarray], R_WT: np.ndarray, path,
                         where: str) -> list[PalmTarget | None]:
    """The palm orientations a subtask's points name, in the world frame (None where a point names
    none); TaskError where a thumb is within THUMB_MIN_ANGLE_DEG of the normal's line."""
    words = {"down": np.array([0.0, 0.0, -1.0]), "up": np.array([0.0, 0.0, 1.0])}
    toward = [j for j, cp in enumerate(sub.points) if cp.palm_normal == "toward_body"]
    inward = dict(zip(toward, inward_trunk_normal_W([points_W[j] for j in toward]), strict=True)) if toward else {}
    out = []
    for j, cp in enumerate(sub.points):
        if not cp.has_palm_target():
            out.append(None)
            continue
        if cp.palm_normal_T:
            normal = R_WT @ np.asarray(cp.palm_normal_T, dtype=float)
        else:
            normal = inward[j] if cp.palm_normal == "toward_body" else words[cp.palm_normal]
        normal = normal / np.linalg.norm(normal)
        thumb = None
        if cp.thumb_T:
            thumb = R_WT @ np.asarray(cp.thumb_T, dtype=float)
            thumb = thumb / np.linalg.norm(thumb)
            if abs(float(thumb @ normal)) > math.cos(math.radians(THUMB_MIN_ANGLE_DEG)):
                raise TaskError(path, f"{where}.points[{j}].thumb_T",
                                f"the thumb {cp.thumb_T} is within {THUMB_MIN_ANGLE_DEG:g} deg of the palm normal's "
                                "line: it names no orientation about it; expected a direction across the normal")
        out.append(PalmTarget(normal_W=normal, thumb_W=thumb))
    return out


def make_force_field_plan(task: Task, points: ForceFieldControlPoints, adonis: Adonis,
                          path: pathlib.Path | str | None = None, *, orientation: bool = False,
                          postures: JointTorquePostures | None = None, trajectory: bool = False,
                          palm_pace: bool = False) -> ForceFieldPlan:
    """Resolves every control point to the world frame at the neutral posture (waist and neck
    servoed there); palm orientations only in orientation mode (`orientation`), refused otherwise.
    An oscillating subtask takes its rhythm from `postures` (the plan the points came from); with
    `trajectory` every subtask does: its EPs follow the plan's path in time (an EP trajectory), with
    `palm_pace` at the moving palm's minimum-jerk pace."""
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    X_WT = adonis.torso_frame().CalcPoseInWorld(context)
    by_id = {s.subtask: s for s in points.subtasks}
    out, q_prev = [], np.zeros(NUM_DOF)
    for k, s in enumerate(task.subtasks):
        if s.id in points.not_applicable:
            continue  # the arm stays where the last subtask the field danced left it
        q_start = q_prev
        if postures is not None:
            q_prev = postures.goal_posture(s.id)
        if s.id not in by_id:
            raise TaskError(path, "subtasks", f"no control points for subtask {s.id} (and it is not in not_applicable)")
        sub = by_id[s.id]
        goals = s.hand_goals()
        if len(goals) > 1 and len(sub.other_points) != len(sub.points):
            raise TaskError(path, f"subtask {s.id} other_points", f"subtask {s.id} moves both hands: expected the "
                            f"other hand's points, as many as points ({len(sub.points)}), got {len(sub.other_points)}")
        tracks = [_resolve_track(adonis, context, X_WT, s.id, hand, goal, cps, path, orientation)
                  for (hand, goal), cps in zip(goals, [sub.points, sub.other_points], strict=False)]
        if s.oscillation is not None or trajectory:
            if postures is None:
                raise TaskError(path, task.where(k, goal=True), f"subtask {s.id} oscillates: the field follows the "
                                "plan's rhythm, which a control-point file does not hold (use the IK plan or a "
                                "posture file)")
            rhythm = make_rhythm(adonis, q_start, postures.key_posture(s.id), s.duration_s,
                                 pace_hand=s.hand if palm_pace else None)
            end, _ = rhythm.at(rhythm.duration_s)
            for track in tracks:
                if s.oscillation is not None:
                    track.via_points_W = None
                track.points_W = [end[HANDS.index(track.hand)].copy()]
                track.elbow_points_W = [end[2 + HANDS.index(track.hand)].copy()]
                track.rhythm = rhythm
        main = dataclasses.replace(tracks[0], move_on=s.move_on, duration_s=s.duration_s, timeout_s=s.timeout_s,
                                   other=tracks[1] if len(tracks) > 1 else None)
        out.append(main)
    plant.SetPositions(context, np.zeros(NUM_DOF))
    hold = {h: adonis.palm_frame(h).CalcPoseInWorld(context).translation().copy() for h in HANDS}
    hold_turn = {}
    for h in HANDS:
        R_WP = adonis.palm_frame(h).CalcPoseInWorld(context).rotation().matrix()
        hold_turn[h] = PalmTarget(normal_W=R_WP[:, 2].copy(), thumb_W=R_WP[:, 0].copy())
    return ForceFieldPlan(subtasks=out, not_applicable=sorted(points.not_applicable), hold_W=hold,
                          hold_turn_W=hold_turn)


def _resolve_track(adonis: Adonis, context, X_WT, subtask_id: int, hand: str, goal, cps: list[ControlPoint], path,
                   orientation: bool) -> FieldSubtask:
    """One hand's control points of a subtask, in the world frame (`make_force_field_plan`)."""
    plant = adonis.plant
    points_W, notes = [], []
    for cp in cps:
        if cp.kind == "torso":
            points_W.append(X_WT.multiply(np.array(cp.p_T_m, dtype=float)))
        elif goal.kind == "joint_posture":
            plant.SetPositions(context, positions_from_mapping(goal.joints_deg, degrees=True))
            points_W.append(adonis.palm_frame(hand).CalcPoseInWorld(context).translation().copy())
            plant.SetPositions(context, np.zeros(NUM_DOF))
        else:
            p_TL = adonis.landmark_frame(goal.landmark).CalcPose(context, adonis.torso_frame()).translation()
            points_W.append(X_WT.multiply(p_TL + np.asarray(goal.offset_T_m, dtype=float)))
        notes.append(cp.note)
    targets, in_force = [], {}
    for j, cp in enumerate(cps):
        for name, angle in cp.arm_servo_deg.items():
            full = f"{hand}_{name}"
            if full not in JOINT_NAMES or not math.isfinite(angle):
                raise TaskError(path, f"subtask {subtask_id} points[{j}].arm_servo_deg.{name}",
                                f"expected an arm joint type with a finite angle, valid: {list(JOINT_TYPES[6:])}")
            in_force[JOINT_NAMES.index(full)] = math.radians(angle)
        targets.append(dict(in_force))
    elbows = [X_WT.multiply(np.array(cp.elbow_p_T_m, dtype=float)) if cp.elbow_p_T_m else None for cp in cps]
    named = [j for j, cp in enumerate(cps) if cp.has_palm_target()]
    if named and not orientation:
        raise TaskError(path, f"subtask {subtask_id} points[{named[0]}].palm_normal",
                        "a palm orientation needs the controller's orientation_fields: true (paper mode has no "
                        "orientation fields)")
    sub = SubtaskControlPoints(subtask=subtask_id, points=cps)
    turns = resolve_palm_targets(sub, points_W, X_WT.rotation().matrix(), path, f"subtask {subtask_id}")
    return FieldSubtask(id=subtask_id, hand=hand, points_W=points_W, notes=notes, servo_targets=targets,
                        elbow_points_W=elbows, palm_targets_W=turns, via_points_W=points_W[:-1])
