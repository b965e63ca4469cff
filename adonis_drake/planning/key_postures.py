"""Planning for the joint-torque controller: key postures -> timed knots -> a C2 spline.

Key postures are a full 20-DOF posture for the end of every subtask, plus intermediate (via)
postures where the direct path would take a body part through another. `planning.ik_postures`
derives them from the dance; a file in the same format (`PosturePlan`) can override them.
Each subtask runs from the previous key posture through its vias to its own, at rest at both ends,
in one of two time scalings (`TIME_SCALINGS`):

- "spline" (the paper's "splines through key postures"): one `CubicWithContinuousSecondDerivatives`
  spline in time through the knots at their times, with zero end velocities. Its acceleration
  steps at a subtask's ends, which a PD filters but a feedforward of the inverse dynamics would
  pass straight to the body as a jerk impulse.
- "minimum_jerk": the path q(s) through the knots (a not-a-knot cubic spline in s, a straight line
  without vias) traversed with the minimum-jerk time scaling s(t) = 10u^3 - 15u^4 + 6u^5,
  u = (t - t0) / T (Drake's `PathParameterizedTrajectory`); a knot at fraction f of the subtask's
  time sits at s(f). Velocity and acceleration are zero at both ends, so the whole dance is C2.

The subtasks are concatenated (`CompositeTrajectory`): the arm that is not dancing holds perfectly
still (a single global spline would make it ring), and every subtask ends at its key posture.
"""

import math
import pathlib
from dataclasses import dataclass, field

import numpy as np
from pydrake.polynomial import Polynomial
from pydrake.trajectories import CompositeTrajectory, PathParameterizedTrajectory, PiecewisePolynomial

from adonis_drake.model import JOINT_NAMES, NUM_DOF, REPO_ROOT, positions_from_mapping
from adonis_drake.planning.targets import cartesian_target_W, palm_normal_angle_deg
from adonis_drake.tasks import Task, TaskError, load_yaml_typed, validate_joint_angles
from adonis_drake.tasks.yaml_loading import required

# The hand-made key postures of tasks/macarena.yaml (experiments/design_key_postures.py).
DEFAULT_POSTURES_PATH = REPO_ROOT / "tasks" / "macarena_joint_torque.yaml"


@dataclass
class ViaPosture:
    """An intermediate posture passed on the way to a subtask's key posture."""

    fraction: float = 0.5  # when it is passed, as a fraction of the subtask's duration (0, 1)
    note: str = ""  # how it was chosen
    joints_deg: dict[str, float] = field(default_factory=dict)  # all 20 joints, degrees


@dataclass
class KeyPosture:
    """The full posture at the end of one subtask."""

    subtask: int = required(0)
    note: str = ""  # how it was chosen
    joints_deg: dict[str, float] = required(default_factory=dict)  # all 20 joints, degrees
    vias: list[ViaPosture] = field(default_factory=list)
    # True: the vias are samples of a rhythm (an oscillation), passed at their times ("spline" time
    # scaling), not points of a path traversed at a minimum-jerk pace.
    timed: bool = False


@dataclass
class PosturePlan:
    """The key and via postures of a dance: the plan both controllers read (planned by IK, or a posture file)."""

    source: str = ""
    postures: list[KeyPosture] = field(default_factory=list)

    def key_posture(self, subtask_id: int) -> KeyPosture:
        for p in self.postures:
            if p.subtask == subtask_id:
                return p
        raise KeyError(subtask_id)

    def goal_posture(self, subtask_id: int) -> np.ndarray:
        """q (rad) at the end of subtask `subtask_id`; subtask 0 is the neutral start."""
        if subtask_id == 0:
            return np.zeros(NUM_DOF)
        return positions_from_mapping(self.key_posture(subtask_id).joints_deg, degrees=True)


def load_joint_torque_postures(path: pathlib.Path | str = DEFAULT_POSTURES_PATH, *,
                               limits_deg: dict[str, tuple[float, float]] | None = None) -> PosturePlan:
    """Loads the key postures and checks them: all 20 joints, finite, within limits, ordered vias."""
    postures = load_yaml_typed(path, PosturePlan)
    for k, p in enumerate(postures.postures):
        _check_full(p.joints_deg, path, f"postures[{k}].joints_deg", limits_deg)
        last = 0.0
        for j, via in enumerate(p.vias):
            where = f"postures[{k}].vias[{j}]"
            if not (isinstance(via.fraction, float) and last < via.fraction < 1.0):
                raise TaskError(path, f"{where}.fraction",
                                f"expected increasing fractions in (0, 1), got {via.fraction!r}")
            last = via.fraction
            _check_full(via.joints_deg, path, f"{where}.joints_deg", limits_deg)
    return postures


def degrees_by_joint(q: np.ndarray) -> dict[str, float]:
    """A posture q (rad, JOINT_NAMES order) as a posture file's {joint: degrees}."""
    return {n: float(math.degrees(q[i])) for i, n in enumerate(JOINT_NAMES)}


def _check_full(joints_deg, path, where, limits_deg) -> None:
    validate_joint_angles(joints_deg, path, where, limits_deg)
    missing = [n for n in JOINT_NAMES if n not in joints_deg]
    if missing:
        raise TaskError(path, where, f"a key posture needs all 20 joints; missing {missing}")


# How close a key posture must bring its subtask's goal at plan time: the dance's own tolerances
# are looser (they judge a simulated run); a plan is exact forward kinematics.
PLAN_JOINT_TOLERANCE_DEG = 1.0
PLAN_CARTESIAN_TOLERANCE_M = 0.02
PLAN_PALM_NORMAL_TOLERANCE_DEG = 15.0


def check_postures_reach_goals(task: Task, postures: PosturePlan, adonis,
                               path: pathlib.Path | str | None = None) -> None:
    """Each subtask's key posture must reach the dance's goal for it (Drake's forward kinematics):
    joint goals within 1 deg (palm normal within 15 deg), Cartesian palm targets within 2 cm. A dance
    edited after its postures were made, or with its subtasks renumbered, fails here, not mid-run."""
    context = adonis.plant.CreateDefaultContext()
    for s in task.subtasks:
        try:
            q = postures.goal_posture(s.id)
        except KeyError:
            raise TaskError(path, "postures", f"no key posture for subtask {s.id}") from None
        where = f"postures[subtask {s.id}]"
        for hand, goal in s.hand_goals():
            _check_goal_at(adonis, context, q, s.id, hand, goal, path, where)


def _check_goal_at(adonis, context, q, subtask_id: int, hand: str, goal, path, where: str) -> None:
    """One hand's goal at a key posture (`check_postures_reach_goals`)."""
    if goal.kind == "joint_posture":
        errors = {n: abs(math.degrees(q[JOINT_NAMES.index(n)]) - a) for n, a in goal.joints_deg.items()}
        worst = max(errors, key=errors.get)
        if errors[worst] > PLAN_JOINT_TOLERANCE_DEG:
            raise TaskError(path, f"{where}.joints_deg.{worst}",
                            f"{errors[worst]:.1f} deg from subtask {subtask_id}'s goal in the dance (tolerance "
                            f"{PLAN_JOINT_TOLERANCE_DEG:g} deg); was the dance edited or renumbered?")
        angle = palm_normal_angle_deg(adonis, q, hand, goal.palm_normal) if goal.palm_normal else 0.0
        if angle > PLAN_PALM_NORMAL_TOLERANCE_DEG:
            raise TaskError(path, where, f"the palm normal is {angle:.0f} deg from {goal.palm_normal} "
                            f"(tolerance {PLAN_PALM_NORMAL_TOLERANCE_DEG:g} deg)")
        return
    adonis.plant.SetPositions(context, q)
    p_WP = adonis.palm_frame(hand).CalcPoseInWorld(context).translation()
    error = float(np.linalg.norm(p_WP - cartesian_target_W(adonis, q, goal)))
    if error > PLAN_CARTESIAN_TOLERANCE_M:
        raise TaskError(path, where, f"puts the {hand} palm {error * 100:.1f} cm from subtask {subtask_id}'s goal "
                        f"({goal.landmark} + offset; tolerance {PLAN_CARTESIAN_TOLERANCE_M * 100:g} cm); "
                        f"was the dance edited or renumbered?")


@dataclass
class SubtaskTiming:
    """When one subtask runs."""

    id: int
    hand: str
    start_s: float
    end_s: float


@dataclass
class JointTorquePlan:
    """Timed knots of the whole dance and the spline through them."""

    timings: list[SubtaskTiming]
    segment_times: list[np.ndarray]  # per subtask: knot times, s
    segment_knots: list[np.ndarray]  # per subtask: (20, k) knot postures, rad
    end_s: float  # end of the simulation (last subtask + settle time)
    time_scaling: str = "spline"  # one of TIME_SCALINGS
    segment_timed: list[bool] = field(default_factory=list)  # per subtask: knots at their times (a rhythm)

    def subtask_trajectories(self) -> list:
        """q_d(t) of each subtask alone (`subtask_trajectory`); a rhythm's through its samples in time."""
        timed = self.segment_timed or [False] * len(self.segment_times)
        return [subtask_trajectory(times, knots, "spline" if rhythm else self.time_scaling)
                for times, knots, rhythm in zip(self.segment_times, self.segment_knots, timed, strict=True)]

    def trajectory(self) -> CompositeTrajectory:
        """q_d(t) of the whole dance: held before the first subtask and after the last."""
        first, last = self.segment_knots[0][:, :1], self.segment_knots[-1][:, -1:]
        return CompositeTrajectory([
            PiecewisePolynomial.ZeroOrderHold([0.0, self.timings[0].start_s], np.hstack([first] * 2)),
            *self.subtask_trajectories(),
            PiecewisePolynomial.ZeroOrderHold([self.timings[-1].end_s, self.end_s], np.hstack([last] * 2))])


TIME_SCALINGS = ("spline", "minimum_jerk")


def minimum_jerk_fraction(tau: float) -> float:
    """Fraction of the way covered at time fraction tau by a minimum-jerk move (Flash & Hogan 1985)."""
    return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)


def subtask_trajectory(times, knots: np.ndarray, time_scaling: str = "spline"):
    """q_d over [times[0], times[-1]] through the (20, k) `knots` at `times`, at rest at both ends, in
    the time scaling named (module docstring)."""
    if time_scaling == "spline":
        zero = np.zeros((NUM_DOF, 1))
        return PiecewisePolynomial.CubicWithContinuousSecondDerivatives(times, knots, zero, zero)
    t0, t1 = float(times[0]), float(times[-1])
    T = t1 - t0
    s = [minimum_jerk_fraction((float(t) - t0) / T) for t in times]
    path = (PiecewisePolynomial.FirstOrderHold(s, knots) if len(s) == 2 else
            PiecewisePolynomial.CubicWithContinuousSecondDerivatives(s, knots, False))  # not-a-knot ends
    # The time scaling's polynomial is in the time since t0 (PiecewisePolynomial's convention).
    scaling = PiecewisePolynomial([np.array([[Polynomial([0.0, 0.0, 0.0, 10 / T**3, -15 / T**4, 6 / T**5])]])],
                                  [t0, t1])
    return PathParameterizedTrajectory(path, scaling)


def subtask_timings(task: Task, *, lead_in_s: float) -> list[SubtaskTiming]:
    """Back-to-back nominal durations after a lead-in at rest."""
    out, t = [], lead_in_s
    for s in task.subtasks:
        out.append(SubtaskTiming(id=s.id, hand=s.hand, start_s=t, end_s=t + s.duration_s))
        t += s.duration_s
    return out


def subtask_schedule(timings: list[SubtaskTiming], end_s: float, time_step: float) -> PiecewisePolynomial:
    """Active subtask id as a piecewise-constant function of time: 0 before the first and after the last.

    The switches sit half a step before each boundary, so the sample at a boundary belongs to the
    subtask that starts there whatever the rounding of the sample times.
    """
    half = 0.5 * time_step
    breaks = [0.0] + [s.start_s - half for s in timings] + [timings[-1].end_s - half, end_s]
    values = [0.0] + [float(s.id) for s in timings] + [0.0, 0.0]
    return PiecewisePolynomial.ZeroOrderHold(breaks, np.array(values)[None, :])


def make_joint_torque_plan(task: Task, postures: PosturePlan, *, lead_in_s: float = 0.25,
                           settle_s: float = 0.5,
                           postures_path: pathlib.Path | str | None = None,
                           time_scaling: str = "spline") -> JointTorquePlan:
    """Times every key and via posture of the dance; `postures_path` names the posture file in errors."""
    timings = subtask_timings(task, lead_in_s=lead_in_s)
    q_prev = np.zeros(NUM_DOF)
    seg_times, seg_knots, seg_timed = [], [], []
    for s, timing in zip(task.subtasks, timings, strict=True):
        try:
            key = postures.key_posture(s.id)
        except KeyError:
            raise TaskError(postures_path, "postures", f"no key posture for subtask {s.id}") from None
        duration = timing.end_s - timing.start_s
        times = [timing.start_s] + [timing.start_s + v.fraction * duration for v in key.vias] + [timing.end_s]
        knots = [q_prev] + [positions_from_mapping(v.joints_deg, degrees=True) for v in key.vias]
        q_goal = positions_from_mapping(key.joints_deg, degrees=True)
        knots.append(q_goal)
        seg_times.append(np.array(times))
        seg_knots.append(np.column_stack(knots))
        seg_timed.append(key.timed)
        q_prev = q_goal
    return JointTorquePlan(timings=timings, segment_times=seg_times, segment_knots=seg_knots,
                           end_s=timings[-1].end_s + settle_s, time_scaling=time_scaling, segment_timed=seg_timed)
