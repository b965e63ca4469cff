"""Via postures that keep a subtask's spline clear where the direct spline is not.

Each subtask's spline (`key_postures.make_joint_torque_plan`) is checked along its length, not only
at the knots (`PlanGeometry.flaw`: clearance of the moving arms and joint limits).
Where it fails, Drake's KinematicTrajectoryOptimization finds collision-free paths (from the straight
line, and through intermediate postures drawn with a fixed seed); samples of each, timed by the
minimum-jerk profile of its arc length, become via postures, and the vias along which the palms
travel least are taken. Between touches the straight way bent around what it passes through
(`_bent_way`) is compared with them too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration
from pydrake.multibody.inverse_kinematics import MinimumDistanceLowerBoundConstraint
from pydrake.planning import KinematicTrajectoryOptimization
from pydrake.solvers import Solve
from pydrake.trajectories import BsplineTrajectory

from adonis_drake.model import HANDS, NUM_DOF
from adonis_drake.planning.key_postures import minimum_jerk_fraction
from adonis_drake.planning.plan_geometry import PATH_SAMPLES, arm_indices, segment_spline

if TYPE_CHECKING:
    from adonis_drake.planning.ik_postures import IkPlanner

CLEARANCE_RAMP_M = 0.25  # an optimised path's bound rises this much per unit of its parameter off an end
MAX_VIAS = 12  # per subtask
MIN_VIA_SPACING = 0.02  # of a subtask's time between vias
PATH_CONTROL_POINTS = 10  # of the B-spline path that KinematicTrajectoryOptimization shapes
DETOURS_COMPARED = 3  # working paths compared by the palms' travel before the shortest is taken
PALM_TRAVEL_SAMPLES = 100  # along a subtask's spline, to measure how far its palms travel
# A path with room to pass is taken over a tight one unless its palms travel more than this times as
# far (the Macarena: 1.1-1.4 where both are natural; 1.9 and 3.9 where the roomy one sweeps the hand
# over the head, which made those subtasks 20-170 times jerkier).
ROOM_WORTH = 1.5
DETOUR_CANDIDATES = 12  # intermediate postures tried when no direct path is found
# Between touches the straight way is also bent around what it passes through: the palm taken
# AROUND_M out of that body, at most AROUND_DEPTH times over (`_bent_way`).
AROUND_M = 0.06
AROUND_DEPTH = 3


def via_postures(planner: IkPlanner, q_start: np.ndarray,
                 q_goal: np.ndarray) -> list[tuple[float, np.ndarray]] | None:
    """(fraction, posture) vias that keep the segment q_start -> q_goal clear along its spline, or
    None if none are found.

    A direct spline that stays `path_clearance_m` clear needs none. Otherwise Drake's
    KinematicTrajectoryOptimization finds collision-free paths (minimum distance at `PATH_SAMPLES`
    points, shortest joint-space length), each sampled into vias until the spline through them is
    clear too: from the straight line, with the clearance bound rising off the ends (room to pass)
    or else with the ends' bound all along (tight), the roomy one unless the palms travel more than
    `ROOM_WORTH` times as far along it (the shortest joint-space path can sweep the hand over the
    head: 2.0 m in a 0.6 s subtask of the Macarena, where the tight one moves it 0.5 m); if neither
    works, through one intermediate posture with room, drawn with a fixed seed (up to
    `DETOUR_CANDIDATES`), the least travel of the first `DETOURS_COMPARED` that work; if none
    does, the same with room around the moving arms only (the other hand resting near the body)."""
    moving = _moving(q_start, q_goal)
    if not moving or planner.flaw(segment_spline(q_start, q_goal, []), moving) is None:
        return []
    direct = {}  # ramp -> (the palms' travel, vias) of the straight-line paths that work
    for ramp_m in (CLEARANCE_RAMP_M, 0.0):
        path = _sound_path(planner, q_start, q_goal, moving, ramp_m)
        vias = path and _vias_along(planner, q_start, q_goal, path, moving)
        if vias:
            direct[ramp_m] = (_palm_travel(planner, q_start, q_goal, vias, moving), vias)
    if direct:
        roomy, tight = direct.get(CLEARANCE_RAMP_M), direct.get(0.0)
        if roomy is None or (tight is not None and roomy[0] > ROOM_WORTH * tight[0]):
            return tight[1]
        return roomy[1]
    # Room around everything first; failing that, room around the moving arms only (the other hand
    # may rest 1 cm off the body, closer than any detour's room, which no detour of this arm widens).
    found = (_detours(planner, q_start, q_goal, moving, exempt_still_pairs=False)
             or _detours(planner, q_start, q_goal, moving, exempt_still_pairs=True))
    return min(found, key=lambda f: f[0])[1] if found else None  # the palms' shortest way: the least hurried


def _detours(planner, q_start, q_goal, moving, *, exempt_still_pairs: bool) -> list[tuple[float, list]]:
    """(the palms' travel, vias) of up to `DETOURS_COMPARED` working paths through one intermediate
    posture with room (`_with_room`), drawn with a fixed seed (up to `DETOUR_CANDIDATES`)."""
    found = []
    rng = np.random.default_rng(0)  # the same candidates on every run: the plan is reproducible
    # Shoulders and elbows drawn at random; the wrists midway (random wrists make the hand's
    # three-joint chart nearly singular: a small turn of the hand then takes large joint speeds).
    index = [i for h in moving for i in arm_indices(h)[:4]]
    for _ in range(DETOUR_CANDIDATES):
        if len(found) == DETOURS_COMPARED:
            break
        q_random = 0.5 * (q_start + q_goal)
        q_random[index] = rng.uniform(planner.lower[index], planner.upper[index])
        detour = _with_room(planner, q_random, list(moving), exempt_still_pairs)
        if detour is None or planner.badness(detour, planner.settings.path_clearance_m, moving) > 0:
            continue
        first = _optimised_path(planner, q_start, detour, moving)
        second = first and _optimised_path(planner, detour, q_goal, moving)
        vias = second and _vias_along(planner, q_start, q_goal, _joined(first, second), moving)
        if vias:
            found.append((_palm_travel(planner, q_start, q_goal, vias, moving), vias))
    return found


def vias_between_touches(planner: IkPlanner, q_start: np.ndarray, q_leave: np.ndarray, q_arrive: np.ndarray,
                         q_goal: np.ndarray) -> list[tuple[float, np.ndarray]] | None:
    """Vias of a step that leaves or makes touches: straight out from q_start to q_leave (the palms
    leaving a touch a little way out from their surfaces), a clear path to q_arrive (the arriving
    palms a little way out from theirs), then straight in to q_goal; timed together by the
    minimum-jerk profile of their joint-space length (the ways in and out, short, come first and
    last, slowest, as a hand leaves and settles on a surface). None if there is no clear path
    between them or the whole has a flaw."""
    middle = _way_between(planner, q_leave, q_arrive)
    if middle is None:
        return None
    path = _joined(_joined(_straight(q_start, q_leave), middle), _straight(q_arrive, q_goal))
    return _vias_along(planner, q_start, q_goal, path, _moving(q_start, q_goal))


def _way_between(planner, q_start, q_goal):
    """A clear path q(s) from q_start to q_goal: of the spline through `via_postures`' vias and the
    straight way bent around what it passes through (`_bent_way`), the one along which the palms
    travel least (a hand going from one touch to the next takes the short way, as a dancer does:
    the path search's detours swept the palm 1.7 m in 0.6 s, over the head and out to the side);
    None if neither is found."""
    vias = via_postures(planner, q_start, q_goal)
    if vias == []:  # the direct spline is clear
        return _spline_path(q_start, q_goal, vias)
    moving = _moving(q_start, q_goal)
    found = [path for path in (vias and _spline_path(q_start, q_goal, vias),
                               _bent_way(planner, q_start, q_goal, moving, AROUND_DEPTH)) if path]
    return min(found, key=lambda path: _path_palm_travel(planner, path, moving), default=None)


def _bent_way(planner, q_start, q_goal, moving, depth: int):
    """The straight way from q_start to q_goal if it is clear; else, up to `depth` times over, bent
    through a posture that takes the palm around what the straight way passes deepest through
    (`_around`), each half bent the same way (a hand from the top of one shoulder to the back of
    the head goes up beside the head and over it); None if a bend finds no posture."""
    straight = _straight(q_start, q_goal)
    if planner.flaw(straight, moving) is None:
        return straight
    q_around = _around(planner, q_start, q_goal, moving) if depth else None
    if q_around is None:
        return None
    first = _bent_way(planner, q_start, q_around, moving, depth - 1)
    second = first and _bent_way(planner, q_around, q_goal, moving, depth - 1)
    return second and _joined(first, second)


def _around(planner, q_start, q_goal, moving) -> np.ndarray | None:
    """A posture near the straight way's least clear point with the palm of the arm there
    `AROUND_M` out of the other body along their normal, with room (`_with_room`)."""
    straight = _straight(q_start, q_goal)
    samples = [(planner.nearest_pair(straight(s), moving), s) for s in np.linspace(0.0, 1.0, 4 * PATH_SAMPLES)]
    samples = [(pair, s) for pair, s in samples if pair is not None]
    if not samples:
        return None
    (distance, bodies, n_BA_T), s = min(samples, key=lambda item: item[0][0])
    side = 0 if bodies[0].startswith(moving) else 1  # the moving arm's body of the pair
    hand = bodies[side].split("_")[0]
    n_T = n_BA_T if side == 0 else -n_BA_T  # out of the other body, toward the moving one
    q_s = straight(s)
    p_TP = planner.palm_T(q_s, hand) + (AROUND_M - distance) * n_T
    # Any way of the palm (its normal within 180 deg): only where it is matters.
    return _with_room(planner, q_s, list(moving), True, palms={hand: (p_TP, n_T, 180.0)})


def _moving(q_start, q_goal) -> tuple[str, ...]:
    """The hands whose arms move between the two postures."""
    return tuple(h for h in HANDS if not np.allclose(q_start[arm_indices(h)], q_goal[arm_indices(h)]))


def _straight(q_start, q_goal):
    """The straight way q(s) from q_start to q_goal in joint space."""
    return lambda s: q_start + s * (q_goal - q_start)


def _spline_path(q_start, q_goal, vias):
    """The subtask's spline through `vias` as a path q(s)."""
    spline = segment_spline(q_start, q_goal, vias)
    return lambda s: spline.value(s).ravel()


def _path_palm_travel(planner, path, moving) -> float:
    """How far (m) the `moving` palms travel along the path q(s)."""
    q = [path(s) for s in np.linspace(0.0, 1.0, PALM_TRAVEL_SAMPLES)]
    return sum(float(np.sum(np.linalg.norm(np.diff([planner.palm_W(x, hand) for x in q], axis=0), axis=1)))
               for hand in moving)


def _palm_travel(planner, q_start, q_goal, vias, moving) -> float:
    """How far (m) the `moving` palms travel along the subtask's spline through `vias`."""
    return _path_palm_travel(planner, _spline_path(q_start, q_goal, vias), moving)


def _optimised_path(planner, q_start, q_goal, moving):
    """`_sound_path` with the bound rising off the ends, else with the ends' bound all along (a
    goal in a tight place, e.g. a hand over a crossed forearm, leaves no room to rise)."""
    return _sound_path(planner, q_start, q_goal, moving, CLEARANCE_RAMP_M) or _sound_path(
        planner, q_start, q_goal, moving, 0.0)


def _sound_path(planner, q_start, q_goal, moving, ramp_m):
    """A collision-free path q(s), s in [0, 1], from KinematicTrajectoryOptimization, or None. Its
    minimum distance is `via_clearance_m`, or less if an end has less (`required_clearance`)."""
    context = planner.diagram.CreateDefaultContext()
    scene_graph = planner.adonis.scene_graph
    filters = scene_graph.collision_filter_manager(scene_graph.GetMyMutableContextFromRoot(context))
    filters.Apply(CollisionFilterDeclaration().ExcludeWithin(planner.still_geometries(moving)))
    if planner.touches:  # the touching pairs may meet near their contact points: `flaw` judges where
        filters.Apply(planner.touch_filter(planner.touches))
    trajopt = KinematicTrajectoryOptimization(NUM_DOF, PATH_CONTROL_POINTS, 4, 1.0)
    # The joints that hold still over the subtask stay where they are; the moving arms' joints, and
    # any other that the subtask turns (the neck toward a gaze), move within their bounds.
    arms = {j for h in moving for j in arm_indices(h)}
    fixed = [i for i in range(NUM_DOF) if i not in arms and np.isclose(q_start[i], q_goal[i])]
    lower, upper = planner.joint_bounds()
    lower[fixed], upper[fixed] = q_start[fixed], q_start[fixed]
    trajopt.AddPositionBounds(lower, upper)
    trajopt.AddPathLengthCost(1.0)
    zero = np.zeros((NUM_DOF, 1))
    for s, q in ((0.0, q_start), (1.0, q_goal)):
        trajopt.AddPathPositionConstraint(q, q, s)
        trajopt.AddPathVelocityConstraint(zero, zero, s)
    plant_context = planner.plant.GetMyMutableContextFromRoot(context)
    # Only pairs with a moving body are bounded (the others keep their distance); off the ends,
    # which may be in touch at 1 cm, the bound rises by `ramp_m` per unit of s up to the via clearance.
    ends = min(planner.clearance(q_start, moving), planner.clearance(q_goal, moving)) - 1e-3
    for s in np.linspace(0.0, 1.0, PATH_SAMPLES)[1:-1]:
        bound = min(planner.settings.via_clearance_m, ends + ramp_m * min(s, 1.0 - s))
        trajopt.AddPathPositionConstraint(
            MinimumDistanceLowerBoundConstraint(planner.plant, bound, plant_context, None, 0.04), s)
    trajopt.SetInitialGuess(BsplineTrajectory(trajopt.basis(), [
        (q_start + (q_goal - q_start) * f).reshape(-1, 1) for f in np.linspace(0.0, 1.0, PATH_CONTROL_POINTS)]))
    # Judged by the clearance along it, not SNOPT's flag (which also fails on tolerances of the cost).
    trajectory = trajopt.ReconstructTrajectory(Solve(trajopt.prog()))

    def path(s: float) -> np.ndarray:
        return trajectory.value(s * trajectory.end_time()).ravel()

    return path if planner.flaw(path, moving) is None else None


def _vias_along(planner, q_start, q_goal, path, moving) -> list[tuple[float, np.ndarray]] | None:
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
    while (worst := planner.flaw(segment_spline(q_start, q_goal, vias), moving)) is not None:
        if len(vias) == MAX_VIAS or any(abs(worst - f) < MIN_VIA_SPACING for f, _ in vias):
            return None
        vias = sorted([*vias, (worst, at(worst))], key=lambda v: v[0])
    return vias


def _with_room(planner, q_ref: np.ndarray, moving: list[str], exempt_still_pairs: bool,
               palms: dict | None = None) -> np.ndarray | None:
    """The posture nearest q_ref with as much room as IK finds (via clearance, or half of it), with
    the `palms` (as `IkPlanner.solve` takes them) where they are asked; with `exempt_still_pairs`,
    pairs of still bodies already closer keep what they have."""
    for room in (planner.settings.via_clearance_m, 0.5 * planner.settings.via_clearance_m):
        via = planner.solve(q_ref, moving, palms=palms or {}, elbows={}, min_distance_m=room, reference=q_ref,
                            exempt_still_pairs=exempt_still_pairs)
        if via is not None:
            return via
    return None


def _joined(first, second):
    """The path that runs `first` over s in [0, 1/2] and `second` over [1/2, 1]."""
    return lambda s: first(2 * s) if s <= 0.5 else second(2 * s - 1)
