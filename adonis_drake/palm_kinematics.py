"""Both palms' world position and velocity from the plant state in one compiled call (the force
field's per-step kinematics).

Through pydrake the same figures take five bound calls a step (set the state, two poses, two
velocities), ~30 us of the force field's ~200 us step in the run, for ~1 us of arithmetic. The
compiled part (`_palm_kinematics.c`) knows no geometry: every joint frame, axis and the palm
offsets are read here from the MultibodyPlant, so the model stays the one source of truth, and
tests/test_palm_kinematics.py checks the results against Drake's kinematics.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame

from adonis_drake import _palm_kinematics


def _pose_numbers(X) -> list[float]:
    """A RigidTransform as R row-major (9) then p (3)."""
    return [*X.rotation().matrix().ravel(), *X.translation()]


def chain_parameters(plant: MultibodyPlant, frames: list[Frame]) -> np.ndarray:
    """The packed joint chains from the world to each frame's body and the frame's origin there
    (layout in `_palm_kinematics.c`): welds and every fixed offset are folded into one fixed pose
    between consecutive revolute joints. Only revolute and weld joints are supported."""
    params: list[float] = [float(len(frames))]
    nq = plant.num_positions()
    for frame in frames:
        path = []
        body = frame.body()
        while body.index() != plant.world_body().index():
            joint = next(plant.get_joint(j) for j in plant.GetJointIndices()
                         if plant.get_joint(j).child_body().index() == body.index())
            path.append(joint)
            body = joint.parent_body()
        pending = RigidTransform()  # from the world, or the last revolute joint's M, to the current body
        revolute = []  # (joint, pose of its F frame in the world or in the previous joint's M)
        for joint in reversed(path):
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_MB = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse()
            kind = joint.type_name()
            if kind == "weld":
                pending = pending @ X_PF @ X_MB
            elif kind == "revolute":
                revolute.append((joint, pending @ X_PF))
                pending = X_MB
            else:
                raise ValueError(f"joint {joint.name()!r} is a {kind} joint; "
                                 "only chains of revolute and weld joints are supported")
        params.append(float(len(revolute)))
        params += _pose_numbers(revolute[0][1] if revolute else pending)
        for i, (joint, _) in enumerate(revolute):
            params += [float(joint.position_start()), float(nq + joint.velocity_start())]
            params += [float(a) for a in joint.revolute_axis()]
            params += _pose_numbers(revolute[i + 1][1] if i + 1 < len(revolute) else pending)
        params += [float(c) for c in frame.GetFixedPoseInBodyFrame().translation()]
    return np.asarray(params, dtype=float)


class PalmKinematics:
    """Callable: x = [q; v] (numpy float64) -> (p_W, v_W), each a tuple of one (x, y, z) tuple per frame."""

    def __init__(self, plant: MultibodyPlant, frames: list[Frame]):
        self._n = len(frames)
        self._params = chain_parameters(plant, frames)
        self._call = _palm_kinematics.point_kinematics

    def __call__(self, x: np.ndarray):
        out = self._call(self._params, x)
        return out[:self._n], out[self._n:]
