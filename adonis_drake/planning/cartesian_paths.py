"""Joint paths that move each palm along its minimum-jerk path (the joint-torque `path: cartesian`).

The IK plan's subtasks run through joint space: a spline through the key and via postures at a
minimum-jerk pace. The palm then takes a curved path at an uneven speed, 2 to 40 times the squared
jerk of the least-jerk move through the same via points (`planning.minimum_jerk`). Human hands
move close to that least-jerk path (Flash & Hogan 1985). Here each subtask keeps its key postures
and its via palms, and the palm moves on that path:

1. **The palm's path.** Each moving palm gets the minimum-jerk quintic from its start, through its
   positions at the plan's via postures, to its end, with the via times optimised
   (`minimum_jerk.via_point_path`). Its squared jerk is the via-point bound that the evaluation
   divides by.
2. **The arm's joint path.** Drake's KinematicTrajectoryOptimization finds it as a quintic B-spline
   (C4) over the subtask's normalised time, with:
   - the key postures at both ends, at rest (zero velocity and acceleration);
   - each moving palm within `PALM_TOLERANCE_M` of its path at `PALM_SAMPLES` instants;
   - the IK plan's joint bounds, and its path clearance at the same instants;
   - a cost keeping it near the joint-space plan at the instant that passes the same vias. This
     cost chooses the arm's swivel about the shoulder-palm line and the palm's orientation, which
     the palm's path leaves free.
   - a cost on the control points' squared third differences, so the path does not wiggle between
     the samples.

   It is solved by SNOPT, or by IPOPT where SNOPT stalls (on 5 of the Macarena's subtasks 1-12,
   exit 44: an ill-conditioned null-space basis), for at most `IPOPT_MAX_ITERATIONS`. The start is
   IK point by point along the palm's path; where that IK finds no posture (the path passes where
   the palm cannot be, e.g. through the shoulder on the way overhead), no joint path can follow the
   path and none is sought. The clearance bound is added only if a path without it comes too close
   somewhere (`CLEARANCE_MARGIN_M` above the path clearance at the samples, as the path dips
   between them).
3. **The result.** The B-spline is sampled at `SAMPLES` instants as timed vias
   (`KeyPosture.timed`: the spline in time through them is q_d). The spline is checked as every
   IK-plan spline is (`PlanGeometry.flaw`: clearance and joint limits), and
   the palm must stay within `PATH_TOLERANCE_M` of its path. A subtask whose path fails keeps its
   joint-space vias, and its note says so.

Oscillations (already timed samples) and subtasks in which no arm moves are kept as they are. The
result is a `PosturePlan`, stored by a hash of its inputs like the IK plan (`plan_store`).

Choice: the palm's path fixes the palm's position only. In subtasks 1-2 the straight line from the
hanging arm to "arm straight out" passes closer to the shoulder than the arm's length, so the elbow
bends on the way (to ~80 deg) and is straight again at the end.
"""

import hashlib
import math
import pathlib
from dataclasses import asdict

import numpy as np
from pydrake.multibody.inverse_kinematics import (
    InverseKinematics,
    MinimumDistanceLowerBoundConstraint,
    PositionConstraint,
)
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import IpoptSolver, Solve, SolverOptions
from pydrake.trajectories import BsplineTrajectory

from adonis_drake.model import HANDS, MODEL_PATH, NUM_DOF, positions_from_mapping
from adonis_drake.planning import key_postures, minimum_jerk, plan_geometry, plan_store
from adonis_drake.planning.key_postures import KeyPosture, PosturePlan, ViaPosture, degrees_by_joint
from adonis_drake.planning.minimum_jerk import MinimumJerkPath, via_point_path
from adonis_drake.planning.plan_geometry import PlanGeometry, Settings, arm_indices, required_clearance, segment_spline
from adonis_drake.planning.progress import PlanProgress
from adonis_drake.tasks import Task, TaskError

PALM_SAMPLES = 40  # instants at which the palm is held to its path
CONTROL_POINTS = 30  # of the B-spline joint path
SAMPLES = 60  # timed vias per subtask: q_d is the cubic spline through them (PATH_TOLERANCE_M checks it)
PALM_TOLERANCE_M = 1e-5  # m, at the samples: an exact equality slows IPOPT 5x, a looser band lets the path wiggle
PATH_TOLERANCE_M = 1e-3  # between the timed vias, checked on the spline
CLEARANCE_MARGIN_M = 0.001  # over the path clearance at the samples: the path dips between them
REFERENCE_COST = 1.0  # weight of |q(u) - q_joint(u)|^2 over the normalised time u, 1/rad^2
SMOOTHNESS_COST = 0.1  # weight of the control points' squared third differences, 1/rad^2
# IPOPT's iterations (its default is 3000): every solve that found a path for the committed dances
# took <= 330, a new user's dance 719 (docs/performance.md); one that ran to 3000 found none, and
# cost 1-2 min of a new dance's planning.
IPOPT_MAX_ITERATIONS = 1000


class CartesianPlanner:
    """Re-plans a dance's subtasks so that the palm moves on its minimum-jerk path (module docstring)."""

    def __init__(self, task: Task, settings: Settings):
        self.task, self.settings = task, settings
        self.geometry = PlanGeometry(task, settings)
        self.plant, self.adonis = self.geometry.plant, self.geometry.adonis
        self._context = self.plant.CreateDefaultContext()

    def palm_W(self, q: np.ndarray, hand: str) -> np.ndarray:
        """p_WP of the `hand`'s palm at posture q (Drake's forward kinematics)."""
        self.plant.SetPositions(self._context, q)
        return self.adonis.palm_frame(hand).CalcPoseInWorld(self._context).translation()

    def postures(self, postures: PosturePlan) -> PosturePlan:
        """Every subtask of `postures` with its palm on its minimum-jerk path, where one is found."""
        with PlanProgress("the palms' minimum-jerk paths", len(self.task.subtasks)) as progress:
            return self._postures(postures, progress)

    def _postures(self, postures: PosturePlan, progress: PlanProgress) -> PosturePlan:
        out, q_start = [], np.zeros(NUM_DOF)
        for s in self.task.subtasks:
            progress.step(f"subtask {s.id}: palm path")
            key = postures.key_posture(s.id)
            q_goal = postures.goal_posture(s.id)
            vias = [(v.fraction, positions_from_mapping(v.joints_deg, degrees=True)) for v in key.vias]
            # An arm moves if it turns by more than the plan's rounding (its postures are stored in
            # degrees: a still arm's read back 1e-14 deg apart, and its palm path was then asked of
            # both arms, where the tapered forearm's crossing of 6 found none).
            moving = tuple(h for h in HANDS if any(not np.allclose(q[arm_indices(h)], q_start[arm_indices(h)])
                                                   for q in [*(v for _, v in vias), q_goal]))
            samples = None if key.timed or not moving else self.subtask(q_start, q_goal, vias, moving, s.hand)
            if samples is None:
                out.append(key if key.timed or not moving else KeyPosture(
                    subtask=key.subtask, joints_deg=key.joints_deg, vias=key.vias,
                    note=f"{key.note}; no joint path keeps the palm on its minimum-jerk path: the joint-space vias"))
            else:
                out.append(KeyPosture(subtask=s.id, joints_deg=key.joints_deg, timed=True,
                                      note=f"{key.note}; the palm on its minimum-jerk path through the via palms "
                                      "(planning.cartesian_paths)",
                                      vias=[ViaPosture(fraction=round(float(u), 9), joints_deg=degrees_by_joint(q))
                                            for u, q in samples]))
            q_start = q_goal
        return PosturePlan(source=f"{postures.source} + adonis_drake.planning.cartesian_paths", postures=out)

    def palm_paths(self, q_start, q_goal, vias, moving) -> dict[str, MinimumJerkPath]:
        """Each moving palm's minimum-jerk path over the normalised time [0, 1]."""
        knots = [q_start, *(q for _, q in vias), q_goal]
        paths = {}
        for hand in moving:
            points = np.array([self.palm_W(q, hand) for q in knots])
            paths[hand] = via_point_path(points[0], points[1:-1], points[-1], 1.0)
        return paths

    def subtask(self, q_start, q_goal, vias, moving, hand) -> list[tuple[float, np.ndarray]] | None:
        """[(u, q)] at the timed vias' instants u in (0, 1), or None where no sound path is found."""
        paths = self.palm_paths(q_start, q_goal, vias, moving)
        joint_path = segment_spline(q_start, q_goal, vias)
        # The instant of the joint-space plan that has passed as many vias as the palm's path has.
        palm_times, plan_times = paths[hand].times, np.array([0.0, *(f for f, _ in vias), 1.0])

        def reference(u: float) -> np.ndarray:
            return joint_path.value(float(np.interp(u, palm_times, plan_times))).ravel()

        # The clearance bound is costly (a SceneGraph query per sample and iteration): first without
        # it, then, where the path comes too close somewhere, with it, from the first path. Where even
        # the first finds none, the harder problem is not tried.
        trajectory = self._optimise(q_start, q_goal, moving, paths, reference, clearance=False)
        samples, spline = self._sampled(q_start, q_goal, trajectory)
        if spline is None:
            return None
        if self.geometry.flaw(spline, moving) is not None:
            trajectory = self._optimise(q_start, q_goal, moving, paths, reference, guess=trajectory)
            samples, spline = self._sampled(q_start, q_goal, trajectory)
            if spline is None or self.geometry.flaw(spline, moving) is not None:
                return None
        for h, path in paths.items():
            if max(np.linalg.norm(self.palm_W(spline.value(u).ravel(), h) - path.value(u))
                   for u in np.linspace(0.0, 1.0, 4 * SAMPLES)) > PATH_TOLERANCE_M:
                return None
        return samples

    @staticmethod
    def _sampled(q_start, q_goal, trajectory):
        """([(u, q)] at the timed vias' instants, the cubic spline through them over [0, 1]), or
        (None, None) without a trajectory."""
        if trajectory is None:
            return None, None
        instants = np.linspace(0.0, 1.0, SAMPLES + 2)[1:-1]
        samples = [(float(u), trajectory.value(u).ravel()) for u in instants]
        knots = np.column_stack([q_start, *(q for _, q in samples), q_goal])
        return samples, key_postures.subtask_trajectory([0.0, *instants, 1.0], knots, "spline")

    def _optimise(self, q_start, q_goal, moving, paths, reference, guess: BsplineTrajectory | None = None,
                  clearance: bool = True) -> BsplineTrajectory | None:
        """The joint path of step 2 of the module docstring (with `clearance`, the clearance bound
        at the samples), or None if neither solver converges; started from `guess`, else from pointwise IK."""
        trajopt = KinematicTrajectoryOptimization(NUM_DOF, CONTROL_POINTS, 6, 1.0)
        trajopt.AddDurationConstraint(1.0, 1.0)
        # The moving arms' joints, and any other the subtask turns (the neck toward a gaze), are free;
        # the rest hold still (held at their start, a turning neck made the bounds inconsistent).
        arms = {i for h in moving for i in arm_indices(h)}
        free = sorted(i for i in range(NUM_DOF) if i in arms or not np.isclose(q_start[i], q_goal[i]))
        fixed = [i for i in range(NUM_DOF) if i not in free]
        lower, upper = self.geometry.joint_bounds()
        lower, upper = np.minimum(lower, np.minimum(q_start, q_goal)), np.maximum(upper, np.maximum(q_start, q_goal))
        lower[fixed], upper[fixed] = q_start[fixed], q_start[fixed]
        trajopt.AddPositionBounds(lower, upper)
        # At rest at the key postures: a clamped quintic B-spline whose first (last) three control
        # points are equal starts (ends) there with zero velocity and acceleration. As bounds, not
        # as path constraints: rows repeating the fixed joints' bounds stall SNOPT (exit 44).
        for j in range(3):
            trajopt.get_mutable_prog().AddBoundingBoxConstraint(q_start, q_start, trajopt.control_points()[:, j])
            trajopt.get_mutable_prog().AddBoundingBoxConstraint(q_goal, q_goal, trajopt.control_points()[:, -1 - j])
        context = self.geometry.segment_context(moving).Clone()  # pairs without a moving body are filtered out
        plant_context = self.plant.GetMyMutableContextFromRoot(context)
        bound = required_clearance((self.geometry.clearance(q_start, moving), self.geometry.clearance(q_goal, moving)),
                                   self.settings.path_clearance_m)
        world = self.plant.world_frame()
        for u in np.linspace(0.0, 1.0, PALM_SAMPLES + 1)[1:-1]:
            for h, path in paths.items():
                p_WP = path.value(u)
                trajopt.AddPathPositionConstraint(PositionConstraint(
                    self.plant, world, p_WP - PALM_TOLERANCE_M, p_WP + PALM_TOLERANCE_M,
                    self.adonis.palm_frame(h), np.zeros(3), plant_context), u)
            if clearance:
                trajopt.AddPathPositionConstraint(MinimumDistanceLowerBoundConstraint(
                    self.plant, bound + CLEARANCE_MARGIN_M, plant_context, None, 0.04), u)
        prog, control_points, basis = trajopt.get_mutable_prog(), trajopt.control_points(), trajopt.basis()
        instants = np.linspace(0.0, 1.0, 2 * PALM_SAMPLES + 1)
        B = np.array([[basis.EvaluateBasisFunctionI(j, u) for j in range(CONTROL_POINTS)] for u in instants])
        q_ref = np.array([reference(u) for u in instants])
        D3 = np.diff(np.eye(CONTROL_POINTS), 3, axis=0)
        w_ref, w_smooth = math.sqrt(REFERENCE_COST / len(instants)), math.sqrt(SMOOTHNESS_COST)
        for i in free:
            prog.Add2NormSquaredCost(w_ref * B, w_ref * q_ref[:, i], control_points[i, :])
            prog.Add2NormSquaredCost(w_smooth * D3, np.zeros(len(D3)), control_points[i, :])
        if guess is None:
            points = self._pointwise(q_start, q_goal, free, paths, reference)
            if points is None:  # the palm's path passes where the palm cannot be
                return None
            guess = BsplineTrajectory(basis, [q.reshape(-1, 1) for q in points])
        trajopt.SetInitialGuess(guess)
        result = Solve(prog)
        if not result.is_success():
            options = SolverOptions()
            options.SetOption(IpoptSolver.id(), "max_iter", IPOPT_MAX_ITERATIONS)
            # The joints that hold still are fixed variables: with IPOPT's default treatment (made
            # parameters) Drake's wrapper crashed the process after a solve it reported optimal (the
            # Macarena's 5 and 6 together on the tapered forearm); as equality constraints it does not.
            options.SetOption(IpoptSolver.id(), "fixed_variable_treatment", "make_constraint")
            result = IpoptSolver().Solve(prog, None, options)
        return trajopt.ReconstructTrajectory(result) if result.is_success() else None

    def _pointwise(self, q_start, q_goal, free, paths, reference) -> list[np.ndarray] | None:
        """The initial guess: IK at each control point's instant, the palm on its path, nearest the
        previous posture (and a little toward the reference); None if at some instant no posture
        inside the joint bounds puts the palm there."""
        lower, upper = self.geometry.joint_bounds()
        out, q = [q_start], q_start
        for u in np.linspace(0.0, 1.0, CONTROL_POINTS)[1:-1]:
            ik = InverseKinematics(self.plant, self._context, with_joint_limits=False)
            v, prog = ik.q(), ik.get_mutable_prog()
            for h, path in paths.items():
                p_WP = path.value(u)
                ik.AddPositionConstraint(self.adonis.palm_frame(h), np.zeros(3), self.plant.world_frame(), p_WP, p_WP)
            for i in range(NUM_DOF):
                if i in free:
                    prog.AddBoundingBoxConstraint(min(lower[i], q_start[i], q_goal[i]),
                                                  max(upper[i], q_start[i], q_goal[i]), v[i])
                else:
                    prog.AddBoundingBoxConstraint(q_start[i], q_start[i], v[i])
            prog.AddQuadraticErrorCost(np.eye(NUM_DOF), q, v)
            prog.AddQuadraticErrorCost(0.1 * np.eye(NUM_DOF), reference(u), v)
            prog.SetInitialGuess(v, q)
            result = Solve(prog)
            if not result.is_success():
                return None
            q = result.GetSolution(v)
            out.append(q)
        return [*out, q_goal]


PLAN_KIND = "cartesian_paths"  # the plan store's name for this planner's plans


def cache_key(task: Task, postures: PosturePlan, settings: Settings) -> str:
    """The plan store's key of the result: the key postures' numbers, the dance's subtask ids and
    hands, the settings, the model and the sources of this planner and of the checks and splines it
    uses; the store adds the solvers' versions."""
    return plan_store.plan_key(PLAN_KIND, {
        "postures": plan_store.postures_digest(postures), "settings": asdict(settings),
        "subtasks": [[s.id, s.hand] for s in task.subtasks],
        "model": hashlib.sha256(MODEL_PATH.read_bytes()).hexdigest(),
        "planner": plan_store.sources_sha256(plan_geometry.__file__, key_postures.__file__, minimum_jerk.__file__,
                                             __file__)})


def cartesian_postures(task: Task, postures: PosturePlan, settings: Settings, *,
                       cache_dir: pathlib.Path | None = plan_store.CACHE_DIR) -> PosturePlan:
    """`postures` with every subtask's palm on its minimum-jerk path (module docstring); the same
    inputs give the same result, read from the plan store after the first time (`plan_store`).
    A dance with touches is refused (TaskError): its touching pairs are planned along joint paths."""
    for k, s in enumerate(task.subtasks):
        touches = [goal.touch for _, goal in s.hand_goals() if goal.touch]
        if touches:
            raise TaskError(None, task.where(k, goal=True), f"the palm touches {touches[0]} here: touches are planned "
                            "along joint-space paths, not palm paths (use the controller's path: joint)")
    return plan_store.stored_postures(PLAN_KIND, cache_key(task, postures, settings),
                                      lambda: CartesianPlanner(task, settings).postures(postures), cache_dir=cache_dir)
