"""The force field's control points, as the control-point file gives them or as derived from the
key postures; their checks.

Each subtask's control points are the EPs its moving hand's basis fields pass through, in order;
the last is the subtask's goal. By default they come from the same key and via postures the
joint-torque controller tracks (`control_points_from_postures`): the palm of every via posture,
then the goal, each with the moving arm's humeral rotation and wrist set-points of that posture, so
both controllers share one source of geometry. A two-hand subtask (co-activation) has points for
both hands, passed in lock-step. `field_plan` resolves them in the world.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import math
import pathlib
from dataclasses import dataclass, field

import numpy as np

from adonis_drake.model import JOINT_NAMES, NUM_DOF, Adonis, positions_from_mapping
from adonis_drake.planning.ik_postures import NECK_JOINTS
from adonis_drake.planning.key_postures import PosturePlan, subtask_trajectory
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
    # The neck's set-points (degrees, by joint name, e.g. neck_rotation) from this point on: where a
    # gaze turns the head (the plan's neck at this point's posture); empty: the neck keeps its own.
    neck_deg: dict[str, float] = field(default_factory=dict)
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



# The arm joints the field's servos hold at the plan's angles on the way (the humeral rotation sets
# the elbow's swivel, which the hand force cannot; the wrists set the hand's orientation).
SERVOED_ARM_JOINTS = ("shoulder_rotation", "wrist_pronation", "wrist_flexion", "wrist_deviation")
# A joint-space subtask whose wrist moves less than this only turns the hand: nothing for a field
# on the palm's position to do (the paper's '*' for the force-driven controller in 3-4). The wrist,
# not the palm: the palm centre sits on the skin, off the forearm's axis, and moves as the hand turns.
ORIENTATION_ONLY_M = 0.02
# The largest swing of the arm about its shoulder (the angle between the shoulder-to-palm lines) and,
# in orientation mode, the largest turn of the palm between two derived control points, deg.
MAX_STEP_DEG = 60.0
# The farthest the plan's palm path may stray from the straight line between two derived control
# points, m (sampled at CHORD_SAMPLES points of the path): the field pulls the palm along that
# line, so where the plan's path curves around the body the line cuts through it (a hand pulled
# straight from hanging to its own ribs went 2 cm into the thigh). Chosen: 3 cm keeps that reach
# clear; 1 cm (the plan's own clearance) also split the Macarena's single reaches out to the side
# into five pulls each; 5 cm left the hand in the thigh.
MAX_CHORD_GAP_M = 0.03
CHORD_SAMPLES = 9
# The palm-normal words of a control point.
PALM_NORMAL_WORDS = ("down", "up", "toward_body")
# A thumb direction closer than this to the palm normal (or its opposite) names no orientation.
THUMB_MIN_ANGLE_DEG = 10.0

def control_points_from_postures(task: Task, postures: PosturePlan, adonis: Adonis, *,
                                 orientation: bool = False) -> ForceFieldControlPoints:
    """Control points from key postures: per subtask, the palm of each via posture (torso frame),
    then the goal; each point carries the moving arm's servo set-points of its posture (joint-space
    subtasks only the humeral rotation: their wrist angles are an orientation goal, which the
    paper's field does not control). With `orientation` (orientation mode) every point also
    carries its posture's palm normal and thumb (the goal's palm-normal word where the dance names
    one), the forearm's rotation is left to the rotational fields (the humeral rotation and the
    wrist's flexion and deviation keep their set-points), and the subtasks that only turn the palm
    are danced."""
    arm = _ArmGeometry(adonis)

    def servo_deg(q: np.ndarray, hand: str, joint_goal: bool) -> dict[str, float]:
        if orientation:
            names = [n for n in SERVOED_ARM_JOINTS if n != "wrist_pronation"]
        else:
            names = SERVOED_ARM_JOINTS[:1] if joint_goal else SERVOED_ARM_JOINTS
        return {n: round(math.degrees(q[JOINT_NAMES.index(f"{hand}_{n}")]), 1) for n in names}

    def swing_deg(q_a: np.ndarray, q_b: np.ndarray, hand: str) -> float:
        """The angle (deg) between the shoulder-to-palm lines of two postures, torso frame."""
        a, b = arm.shoulder_to_palm_T(q_a, hand), arm.shoulder_to_palm_T(q_b, hand)
        return math.degrees(math.acos(min(max(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1.0), 1.0)))

    def turn_deg(q_a: np.ndarray, q_b: np.ndarray, hand: str) -> float:
        """The angle (deg) the palm turns between two postures."""
        R_a, R_b = arm.X_TP(q_a, hand).rotation(), arm.X_TP(q_b, hand).rotation()
        return math.degrees((R_b @ R_a.inverse()).ToAngleAxis().angle())

    def chord_gap_m(path, a, b, hand: str) -> float:
        """How far the plan's palm path from knot a to knot b strays from the straight line between
        its ends (m, torso frame; CHORD_SAMPLES points along it)."""
        p_a, p_b = arm.palm_T(a[1], hand), arm.palm_T(b[1], hand)
        chord = p_b - p_a
        gap = 0.0
        for u in np.linspace(0.0, 1.0, CHORD_SAMPLES)[1:-1]:
            p = arm.palm_T(np.asarray(path.value(a[0] + u * (b[0] - a[0]))).ravel(), hand)
            along = min(max(float((p - p_a) @ chord) / max(float(chord @ chord), 1e-12), 0.0), 1.0)
            gap = max(gap, float(np.linalg.norm(p - (p_a + along * chord))))
        return gap

    def palm_fields(q: np.ndarray, hand: str, word: str = "") -> dict:
        """The posture's palm normal (or the dance's word for it) and thumb, torso frame."""
        if not orientation:
            return {}
        R_TP = arm.X_TP(q, hand).rotation().matrix()
        normal = {"palm_normal": word} if word else {"palm_normal_T": _rounded(R_TP[:, 2])}
        return {**normal, "thumb_T": _rounded(R_TP[:, 0])}

    def neck_deg(q: np.ndarray, gaze: bool) -> dict[str, float]:
        return {n: round(math.degrees(q[JOINT_NAMES.index(n)]), 1) for n in NECK_JOINTS} if gaze else {}

    def hand_points(knots, hand: str, goal, gaze: bool = False) -> list[ControlPoint]:
        joint_goal = goal.kind == "joint_posture"
        points = []
        for fraction, q_via in knots[1:-1]:
            points.append(ControlPoint(kind="torso", p_T_m=_rounded(arm.palm_T(q_via, hand)),
                                       note=f"palm of the plan's posture at {fraction:.4g} of the subtask",
                                       arm_servo_deg=servo_deg(q_via, hand, joint_goal), neck_deg=neck_deg(q_via, gaze),
                                       elbow_p_T_m=_rounded(arm.elbow_T(q_via, hand)), **palm_fields(q_via, hand)))
        q_goal = knots[-1][1]
        points.append(ControlPoint(kind="goal", note="the dance's goal",
                                   arm_servo_deg=servo_deg(q_goal, hand, joint_goal), neck_deg=neck_deg(q_goal, gaze),
                                   elbow_p_T_m=_rounded(arm.elbow_T(q_goal, hand)),
                                   **palm_fields(q_goal, hand, goal.palm_normal if joint_goal else "")))
        return points

    out, not_applicable, q_prev = [], [], np.zeros(NUM_DOF)
    for s in task.subtasks:
        key = postures.key_posture(s.id)
        q_goal = positions_from_mapping(key.joints_deg, degrees=True)
        joint_goal = s.goal.kind == "joint_posture"
        if (joint_goal and not orientation and s.oscillation is None and s.other_goal is None
                and np.linalg.norm(arm.wrist_T(q_goal, s.hand) - arm.wrist_T(q_prev, s.hand)) < ORIENTATION_ONLY_M):
            not_applicable.append(s.id)
        else:
            knots = [(0.0, q_prev), *((via.fraction, positions_from_mapping(via.joints_deg, degrees=True))
                                      for via in key.vias), (1.0, q_goal)]
            if key.timed:  # an oscillation: its EPs follow the plan's rhythm (make_force_field_plan)
                knots = [knots[0], knots[-1]]
            else:
                hands = [hand for hand, _ in s.hand_goals()]

                def too_far(path, a, b, hands=hands) -> bool:
                    return any(swing_deg(a[1], b[1], hand) > MAX_STEP_DEG
                               or (orientation and turn_deg(a[1], b[1], hand) > MAX_STEP_DEG)
                               or chord_gap_m(path, a, b, hand) > MAX_CHORD_GAP_M for hand in hands)
                knots = split_large_steps(knots, too_far)
            goals = s.hand_goals()
            out.append(SubtaskControlPoints(subtask=s.id, points=hand_points(knots, *goals[0], s.gaze is not None),
                                            other_points=hand_points(knots, *goals[1]) if len(goals) > 1 else []))
        q_prev = q_goal
    return ForceFieldControlPoints(
        source=f"derived from the key postures ({postures.source})", not_applicable=not_applicable,
        not_applicable_reason="the subtask only turns the palm: a field on the palm's position cannot express it "
        "(the paper marks these subtasks '*' for the force-driven controller)", subtasks=out)


class _ArmGeometry:
    """Where an arm's palm, elbow (the forearm's origin) and wrist (the hand's origin) are in the
    torso frame at a posture, by Drake's kinematics."""

    def __init__(self, adonis: Adonis):
        self._adonis, self._plant, self._torso = adonis, adonis.plant, adonis.torso_frame()
        self._context = self._plant.CreateDefaultContext()

    def _pose(self, q: np.ndarray, frame):
        self._plant.SetPositions(self._context, q)
        return frame.CalcPose(self._context, self._torso)

    def _body(self, hand: str, part: str):
        return self._plant.GetBodyByName(f"{hand}_{part}").body_frame()

    def X_TP(self, q: np.ndarray, hand: str):
        return self._pose(q, self._adonis.palm_frame(hand))

    def palm_T(self, q: np.ndarray, hand: str) -> np.ndarray:
        return self.X_TP(q, hand).translation()

    def elbow_T(self, q: np.ndarray, hand: str) -> np.ndarray:
        return self._pose(q, self._body(hand, "forearm")).translation()

    def wrist_T(self, q: np.ndarray, hand: str) -> np.ndarray:
        return self._pose(q, self._body(hand, "hand")).translation()

    def shoulder_to_palm_T(self, q: np.ndarray, hand: str) -> np.ndarray:
        return self.palm_T(q, hand) - self._pose(q, self._body(hand, "upper_arm")).translation()


def _rounded(p: np.ndarray) -> list[float]:
    """A point or direction as a control-point file writes it, to 1e-4 (0.1 mm)."""
    return [round(float(x), 4) for x in p]


def split_large_steps(knots: list[tuple[float, np.ndarray]], too_far,
                      depth: int = 3) -> list[tuple[float, np.ndarray]]:
    """The plan's knots (fraction of the subtask, posture), with postures of the plan's own path
    (the minimum-jerk trajectory through them, as the joint-torque controller runs it) inserted
    halfway wherever `too_far(path, a, b)` says the step from knot a to knot b is too large for a
    straight pull (up to `depth` halvings). The field pulls a palm in a straight line toward its EP:
    from a hanging arm to a point above the head that line runs along the arm itself, where the
    force turns no joint (J^T F = 0) and the arm never starts; where the plan's path curves around
    the body the line cuts through it; a rotational basis turns the shortest way, which for a near
    half turn is either way (and one way runs the forearm into its pronation limit). Points along
    the plan's own path give all three the plan's way."""
    path = subtask_trajectory([f for f, _ in knots], np.column_stack([q for _, q in knots]), "minimum_jerk")

    def halves(a, b, levels):
        if levels == 0 or not too_far(path, a, b):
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
            for name, angle in cp.neck_deg.items():
                if name not in NECK_JOINTS or not is_finite_number(angle):
                    raise TaskError(path, f"{where}.neck_deg.{name}",
                                    f"expected a neck joint {list(NECK_JOINTS)} with a finite angle (deg)")
        if sub.points[-1].kind != "goal":
            raise TaskError(path, f"subtasks[{k}].points", "the last control point must be the goal (kind: goal)")
    return points


