"""Independent routes the oracle tests share: computed here by other formulas than the code under
test uses (not Drake's AngleAxis, not the law's tabulated bell)."""

import math

import numpy as np

# How far past a bound SNOPT's answer may lie: it meets constraints to its feasibility tolerance
# (about 1e-6 of each constraint's scale), so a palm planned within a 3 mm box may be 1.3 um
# outside it and a palm within 10 deg of its way 2e-6 deg past.
SOLVER_POSITION_SLACK_M = 1e-5
SOLVER_ANGLE_SLACK_DEG = 1e-3


def angle_axis(R: np.ndarray) -> tuple[np.ndarray, float]:
    """(axis, angle) of a rotation matrix: angle from the trace, axis from the skew-symmetric part
    (0 < angle < pi)."""
    angle = math.acos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0))
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / (2.0 * math.sin(angle))
    return axis, angle


def min_jerk_speed_at_remaining_fraction(rho: float) -> float:
    """The minimum-jerk speed shape 30 tau^2 (1 - tau)^2 at remaining fraction rho, tau from
    1 - rho = 10 tau^3 - 15 tau^4 + 6 tau^5 by bisection."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if 10 * mid**3 - 15 * mid**4 + 6 * mid**5 < 1 - rho:
            lo = mid
        else:
            hi = mid
    tau = 0.5 * (lo + hi)
    return 30 * tau**2 * (1 - tau) ** 2


def body_pair_distances(meter, q: np.ndarray) -> dict[frozenset, float]:
    """Body pair -> signed distance (m) at posture q, every pair within 25 cm, by SceneGraph's
    pairwise closest points on the model's shapes (`meter`: an evaluation ClearanceMeter)."""
    meter.adonis.plant.SetPositions(meter._plant_context, q)
    query = meter.adonis.scene_graph.get_query_output_port().Eval(meter._sg_context)
    out = {}
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.25):
        bodies = meter._bodies((pair.id_A, pair.id_B))
        out[bodies] = min(out.get(bodies, np.inf), pair.distance)
    return out
