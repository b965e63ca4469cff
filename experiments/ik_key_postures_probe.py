"""Probe for issue 14's IK key postures: which Cartesian goals of the dance Drake's
InverseKinematics reaches with the palm at the target, the palm facing the body surface (within
20 deg) and at least 1 cm between every pair of bodies not joined by a joint.

Each subtask moves one arm; every other joint keeps the previous subtask's posture; a hand resting
on an earlier goal and the moving hand's own goal contact are exempt from the distance bound (a
collision filter on the IK's SceneGraph context). The surface normal is the direction of the
dance's offset from the landmark. Prints, per subtask, whether SNOPT found a posture within 20
starts and where the elbow ended (torso frame). Run: .venv/bin/python experiments/ik_key_postures_probe.py
"""

import math

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from adonis_drake.model import JOINT_NAMES, make_adonis_diagram
from adonis_drake.planning.key_postures import load_joint_torque_postures
from adonis_drake.tasks import load_task

PALM_TOLERANCE_M = 0.003
PALM_NORMAL_TOLERANCE_DEG = 20.0
MIN_DISTANCE_M = 0.01
STARTS = 20


def main() -> None:
    diagram, adonis = make_adonis_diagram()
    plant, scene_graph = adonis.plant, adonis.scene_graph
    task, postures = load_task(), load_joint_torque_postures()
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    q_prev, held = np.zeros(len(JOINT_NAMES)), {}
    for s in task.subtasks:
        if s.goal.kind != "cartesian":
            q_prev = postures.goal_posture(s.id)
            continue
        context = diagram.CreateDefaultContext()
        plant_context = plant.GetMyMutableContextFromRoot(context)
        filters = scene_graph.collision_filter_manager(scene_graph.GetMyMutableContextFromRoot(context))
        goal_body = adonis.landmark_frame(s.goal.landmark).body()
        for hand, body in {**held, s.hand: goal_body}.items():
            filters.Apply(CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet(plant.GetCollisionGeometriesForBody(plant.GetBodyByName(f"{hand}_hand"))),
                GeometrySet(plant.GetCollisionGeometriesForBody(body))))
        ik = InverseKinematics(plant, plant_context, with_joint_limits=True)
        q, prog, torso = ik.q(), ik.get_mutable_prog(), adonis.torso_frame()
        plant.SetPositions(plant_context, q_prev)
        offset = np.asarray(s.goal.offset_T_m, dtype=float)
        p_TG = adonis.landmark_frame(s.goal.landmark).CalcPose(plant_context, torso).translation() + offset
        ik.AddPositionConstraint(adonis.palm_frame(s.hand), np.zeros(3), torso, p_TG - PALM_TOLERANCE_M,
                                 p_TG + PALM_TOLERANCE_M)
        ik.AddAngleBetweenVectorsConstraint(torso, -offset / np.linalg.norm(offset), adonis.palm_frame(s.hand),
                                            np.array([0.0, 0.0, 1.0]), 0.0, math.radians(PALM_NORMAL_TOLERANCE_DEG))
        ik.AddMinimumDistanceLowerBoundConstraint(MIN_DISTANCE_M, 5 * MIN_DISTANCE_M)
        for i, name in enumerate(JOINT_NAMES):
            if not name.startswith(s.hand):
                prog.AddBoundingBoxConstraint(q_prev[i], q_prev[i], q[i])
        reference = postures.goal_posture(s.id)
        prog.AddQuadraticErrorCost(np.eye(len(JOINT_NAMES)), reference, q)
        rng = np.random.default_rng(0)
        for start in range(STARTS):
            guess = reference if start == 0 else np.clip(reference + rng.normal(0.0, 0.5, len(q)), lower, upper)
            prog.SetInitialGuess(q, guess)
            result = Solve(prog)
            if result.is_success():
                break
        plant.SetPositions(plant_context, result.GetSolution(q))
        elbow = plant.GetBodyByName(f"{s.hand}_forearm").body_frame().CalcPose(plant_context, torso).translation()
        verdict = "solved" if result.is_success() else "NO POSTURE"
        print(f"subtask {s.id:2d} ({s.hand:5s} to {s.goal.landmark:18s}): {verdict} after {start + 1} start(s); "
              f"elbow_T {elbow.round(3)}")
        if result.is_success():
            q_prev = result.GetSolution(q)
            held[s.hand] = goal_body


if __name__ == "__main__":
    main()
