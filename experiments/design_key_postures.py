"""How the joint-torque key postures were chosen: IK, rounded to whole degrees, written as data.

Subtasks 1-4 take the dance file's joint goals as they are. For each right-hand Cartesian subtask
(5, 7, 9, 11) IK solves for the right arm's seven joints (the rest held at the previous key
posture) with the palm centre on the goal, the palm normal toward the body surface, at least
`CLEARANCE_M` between every unfiltered pair of bodies, 5 deg inside every joint limit, and a cost
toward a hand-written starting guess; the left-hand subtask that follows (6, 8, 10, 12) is its
mirror image, so the dance is symmetric. Via postures are IK solutions for hand-picked palm
waypoints (in front of the face, over the head, beside the head, in front of the belly) with a
larger clearance; the script then samples the planned spline and prints its clearance to the head
and torso per subtask.

Usage: python experiments/design_key_postures.py [--write]   (--write rewrites the posture file)
"""

import argparse
import math

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from adonis_drake.evaluation.goals import ClearanceMeter
from adonis_drake.model import ARM_JOINTS, JOINT_NAMES, NUM_DOF, make_adonis_diagram, positions_from_mapping
from adonis_drake.planning.key_postures import (
    DEFAULT_POSTURES_PATH,
    KeyPosture,
    PosturePlan,
    ViaPosture,
    make_joint_torque_plan,
)
from adonis_drake.planning.targets import cartesian_target_W
from adonis_drake.tasks import load_task

# Key postures: hand/forearm at least this far from every other body; the first of these that IK
# satisfies is used (the ribs and the back of the head leave less room).
CLEARANCES_M = (0.02, 0.015, 0.01)
VIA_CLEARANCE_M = 0.05  # vias: more room, the arm passes them at speed
# The wrist chart (pronation, flexion, deviation) is singular at flexion +-90 deg, where the hand's
# tiny inertia would break the explicit PD's stability bound: keep wrist flexion within this.
WRIST_FLEXION_MAX_DEG = (35.0,)
LIMIT_MARGIN_DEG = 5.0

# Palm normal (world) that lays the palm on each landmark's surface.
PALM_NORMAL_W = {"left_shoulder_top": [0, 0, -1], "right_shoulder_top": [0, 0, -1], "head_back": [1, 0, 0],
                 "left_ribs": [-1, 0, 0], "right_ribs": [-1, 0, 0], "right_hip": [0, 1, 0], "left_hip": [0, -1, 0]}

# Starting guesses for the right arm (degrees).
GUESSES = {
    5: {"right_shoulder_flexion": 100, "right_shoulder_abduction": -35, "right_shoulder_rotation": 70,
        "right_elbow_flexion": 100},
    7: {"right_shoulder_flexion": 170, "right_shoulder_abduction": 10, "right_shoulder_rotation": 50,
        "right_elbow_flexion": 120},
    9: {"right_shoulder_flexion": 30, "right_shoulder_abduction": -10, "right_shoulder_rotation": 75,
        "right_elbow_flexion": 95, "right_wrist_pronation": 60},
    11: {"right_shoulder_flexion": -40, "right_shoulder_abduction": 20, "right_shoulder_rotation": 20,
         "right_elbow_flexion": 90},
}
# Right-hand palm waypoints of the via postures, by subtask: (fraction of the subtask, p_W in m,
# starting guess for the right arm in degrees, why).
VIAS = {
    7: [(0.35, [0.25, -0.12, 1.78], {"right_shoulder_flexion": 140, "right_elbow_flexion": 60},
         "palm raised in front of the face, so the forearm clears the head"),
        (0.7, [0.02, -0.16, 1.86], {"right_shoulder_flexion": 170, "right_elbow_flexion": 80},
         "palm over the right of the head on its way behind it")],
    9: [(0.3, [-0.05, -0.32, 1.70], {"right_shoulder_flexion": 130, "right_shoulder_abduction": 50,
                                     "right_shoulder_rotation": 0, "right_elbow_flexion": 100},
         "palm out to the right of the head, so the forearm leaves it without cutting through"),
        (0.65, [0.32, -0.08, 1.38], {"right_shoulder_flexion": 60, "right_shoulder_abduction": 0,
                                     "right_shoulder_rotation": 40, "right_elbow_flexion": 70},
         "palm in front of the chest, forearm clear of the torso")],
    11: [(0.3, [0.30, 0.08, 1.26], {"right_shoulder_flexion": 45, "right_shoulder_abduction": -10,
                                    "right_shoulder_rotation": 60, "right_elbow_flexion": 60},
          "palm drawn forward off the ribs before crossing back"),
         (0.6, [0.28, -0.16, 1.10], {"right_shoulder_flexion": 20, "right_shoulder_abduction": 0,
                                     "right_shoulder_rotation": 20, "right_elbow_flexion": 80},
          "palm in front of the right of the belly before dropping to the hip")],
}
RIGHT = [JOINT_NAMES.index(n) for n in ARM_JOINTS["right"]]
LEFT = [JOINT_NAMES.index(n) for n in ARM_JOINTS["left"]]


def mirror_right_arm_onto_left(q: np.ndarray, q_right: np.ndarray) -> np.ndarray:
    """q with the left arm set to the mirror image of q_right's right arm (same angles by design)."""
    out = q.copy()
    out[LEFT] = q_right[RIGHT]
    return out


def solve_ik(diagram, adonis, q_fixed, p_W, normal_W, guess_deg, clearance, wrist_max_deg):
    """Right-arm IK with every other joint held at q_fixed; returns (success, q)."""
    context = diagram.CreateDefaultContext()
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    ik = InverseKinematics(adonis.plant, plant_context)
    q = ik.q()
    palm = adonis.palm_frame("right")
    p_W = np.asarray(p_W, dtype=float)
    ik.AddPositionConstraint(palm, np.zeros(3), adonis.plant.world_frame(), p_W - 0.005, p_W + 0.005)
    if normal_W is not None:
        ik.AddAngleBetweenVectorsConstraint(adonis.plant.world_frame(), np.array(normal_W, float), palm,
                                            np.array([0, 0, 1.0]), 0.0, math.radians(45))
    # Clearance of the moving hand and forearm from the head and torso (pairs with the arm that
    # holds still are constants, and must not make the problem infeasible).
    plant = adonis.plant
    for moving in ("right_hand", "right_forearm"):
        for trunk in ("torso", "head"):
            for a in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(moving)):
                for b in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(trunk)):
                    ik.AddDistanceConstraint((a, b), clearance, np.inf)
    lo = adonis.position_lower_limits() + math.radians(LIMIT_MARGIN_DEG)
    hi = adonis.position_upper_limits() - math.radians(LIMIT_MARGIN_DEG)
    for i in range(NUM_DOF):
        if JOINT_NAMES[i] == "right_wrist_flexion":
            bound = math.radians(wrist_max_deg)
            ik.prog().AddBoundingBoxConstraint(-bound, bound, q[i])
        elif i in RIGHT:
            ik.prog().AddBoundingBoxConstraint(lo[i], hi[i], q[i])
        else:
            ik.prog().AddBoundingBoxConstraint(q_fixed[i], q_fixed[i], q[i])
    q_guess = positions_from_mapping(guess_deg, degrees=True, base=q_fixed)
    ik.prog().AddQuadraticErrorCost(np.eye(NUM_DOF), q_guess, q)
    ik.prog().SetInitialGuess(q, q_guess)
    result = Solve(ik.prog())
    return result.is_success(), result.GetSolution(q)


def _rounded(q: np.ndarray) -> dict[str, float]:
    return {n: round(math.degrees(q[i]), 1) for i, n in enumerate(JOINT_NAMES)}


def design() -> PosturePlan:
    """Solves every key and via posture of the dance."""
    diagram, adonis = make_adonis_diagram()
    task = load_task()
    q = np.zeros(NUM_DOF)
    postures = []
    for s in task.subtasks:
        vias = []
        if s.goal.kind == "joint_posture":
            q = positions_from_mapping(s.goal.joints_deg, degrees=True, base=q)
            note = "the dance file's joint goal; other joints hold"
        elif s.hand == "right":
            for fraction, p_W, guess, why in VIAS.get(s.id, []):
                ok, q_via = solve_ik(diagram, adonis, q, p_W, None, guess, VIA_CLEARANCE_M, WRIST_FLEXION_MAX_DEG[0])
                vias.append(ViaPosture(fraction=fraction, note=f"IK{'' if ok else ' (best effort)'}: {why}",
                                       joints_deg=_rounded(q_via)))
            p_goal = cartesian_target_W(adonis, q, s.goal)
            for clearance, wrist in [(c, w) for w in WRIST_FLEXION_MAX_DEG for c in CLEARANCES_M]:
                ok, q_new = solve_ik(diagram, adonis, q, p_goal, PALM_NORMAL_W[s.goal.landmark], GUESSES[s.id],
                                     clearance, wrist)
                if ok:
                    break
            q = q_new
            note = (f"IK{'' if ok else ' (best effort)'}: palm on the goal, palm toward the body within 45 deg, "
                    f">= {clearance * 100:g} cm clearance, wrist flexion within {wrist:g} deg, 5 deg inside "
                    "the limits; rounded to 0.1 deg")
        else:
            previous = postures[-1]
            q_right = positions_from_mapping(previous.joints_deg, degrees=True)
            for via in previous.vias:
                q_via = mirror_right_arm_onto_left(q, positions_from_mapping(via.joints_deg, degrees=True))
                vias.append(ViaPosture(fraction=via.fraction, note=f"mirror of subtask {previous.subtask}'s via",
                                       joints_deg=_rounded(q_via)))
            q = mirror_right_arm_onto_left(q, q_right)
            note = f"mirror image of subtask {previous.subtask} on the left arm"
        q = positions_from_mapping(_rounded(q), degrees=True)
        postures.append(KeyPosture(subtask=s.id, note=note, joints_deg=_rounded(q), vias=vias))
    return PosturePlan(source="experiments/design_key_postures.py", postures=postures)


def planned_clearance(postures: PosturePlan) -> dict[int, float]:
    """Smallest hand/forearm - head/torso distance of the planned spline, per subtask, sampled at 10 ms."""
    task = load_task()
    plan = make_joint_torque_plan(task, postures)
    trajectory = plan.trajectory()
    meter = ClearanceMeter()
    out = {}
    for timing in plan.timings:
        ts = np.arange(timing.start_s, timing.end_s + 1e-9, 0.01)
        out[timing.id] = min(meter.clearance(trajectory.value(t).ravel())[0] for t in ts)
    return out


def planned_stability(postures: PosturePlan) -> dict[int, float]:
    """Largest dt * lambda_max(M^-1 Kd) along the planned spline (default gains), per subtask."""
    from adonis_drake.servos import PdGains, pd_stability_number

    _, adonis = make_adonis_diagram()
    _, kd = PdGains().vectors()
    plan = make_joint_torque_plan(load_task(), postures)
    trajectory = plan.trajectory()
    return {timing.id: max(pd_stability_number(adonis, kd, trajectory.value(t).ravel(), 1e-3)
                           for t in np.linspace(timing.start_s, timing.end_s, 21)) for timing in plan.timings}


def to_yaml(postures: PosturePlan) -> str:
    """The posture file's text: comments, then one flow mapping of 20 joints per posture."""
    def angles(d):
        items = [f"{n}: {d[n]:g}" for n in JOINT_NAMES]
        rows = [", ".join(items[i:i + 5]) for i in range(0, len(items), 5)]
        return "{" + (",\n" + " " * 17).join(rows) + "}"

    lines = [
        "# Key postures of the joint-torque controller (paper Section 6): the full 20-DOF posture at the",
        "# end of every subtask of tasks/macarena.yaml, in degrees, plus intermediate (via) postures where",
        "# the direct joint-space path would take a hand or forearm through the head or torso. Each note",
        "# says how the posture was chosen. GENERATED by experiments/design_key_postures.py --write;",
        "# joint signs: see README (The model).",
        f'source: "{postures.source}"',
        "postures:",
    ]
    for p in postures.postures:
        lines += [f"  - subtask: {p.subtask}", f'    note: "{p.note}"', f"    joints_deg: {angles(p.joints_deg)}"]
        if p.vias:
            lines.append("    vias:")
            for v in p.vias:
                lines += [f"      - fraction: {v.fraction}", f'        note: "{v.note}"',
                          f"        joints_deg: {angles(v.joints_deg)}".replace("\n" + " " * 17, "\n" + " " * 21)]
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"rewrite {DEFAULT_POSTURES_PATH}")
    args = parser.parse_args()
    postures = design()
    for p in postures.postures:
        print(p.subtask, p.note[:60], {k: v for k, v in p.joints_deg.items() if k in ARM_JOINTS["right"]})
    stability = planned_stability(postures)
    for k, d in planned_clearance(postures).items():
        print(f"subtask {k}: planned clearance {d * 100:.1f} cm, PD stability number {stability[k]:.2f}")
    if args.write:
        DEFAULT_POSTURES_PATH.write_text(to_yaml(postures))
        print(f"wrote {DEFAULT_POSTURES_PATH}")


if __name__ == "__main__":
    main()
