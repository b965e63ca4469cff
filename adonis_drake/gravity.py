"""The joint torques that hold Adonis against gravity, -tau_g(q), in one compiled call (the force
field's servos).

Drake's InverseDynamics computes the same in gravity-compensation mode at ~66k instructions a step
(12% of the force-field dance): its own context, a full inverse-dynamics pass. The compiled part
(`_gravity.c`) knows no model: every body's inboard joint, mass and centre of mass are read here
from the MultibodyPlant, and tests/test_gravity.py checks the torques against
MultibodyPlant.CalcGravityGeneralizedForces.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from adonis_drake import _gravity


def _pose_numbers(X) -> list[float]:
    """A RigidTransform as R row-major (9) then p (3)."""
    return [*X.rotation().matrix().ravel(), *X.translation()]


def tree_parameters(plant: MultibodyPlant) -> np.ndarray:
    """Gravity and the packed body tree, base to tip (layout in `_gravity.c`), from the plant's
    default parameters. Only revolute and weld joints are supported."""
    world = plant.world_body().index()
    inboard = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        inboard[joint.child_body().index()] = joint

    def depth(body_index) -> int:
        d = 0
        while body_index != world:
            body_index = inboard[body_index].parent_body().index()
            d += 1
        return d

    bodies = sorted(inboard, key=lambda b: (depth(b), int(b)))
    position = {b: i for i, b in enumerate(bodies)}
    params = [float(g) for g in plant.gravity_field().gravity_vector()] + [float(len(bodies))]
    nq = plant.num_positions()
    for b in bodies:
        joint = inboard[b]
        parent = joint.parent_body().index()
        kind = joint.type_name()
        if kind == "revolute":
            indices = [joint.position_start(), nq + joint.velocity_start(), joint.velocity_start()]
            axis = joint.revolute_axis()
        elif kind == "weld":
            indices, axis = [-1, -1, -1], np.zeros(3)
        else:
            raise ValueError(f"joint {joint.name()!r} is a {kind} joint; "
                             "only trees of revolute and weld joints are supported")
        body = plant.get_body(b)
        params += [float(position[parent]) if parent != world else -1.0, *map(float, indices)]
        params += _pose_numbers(joint.frame_on_parent().GetFixedPoseInBodyFrame())
        params += [float(a) for a in axis]
        params += _pose_numbers(joint.frame_on_child().GetFixedPoseInBodyFrame().inverse())
        params += [float(body.default_mass()), *map(float, body.default_com())]
    return np.asarray(params, dtype=float)


class GravityCompensation:
    """Callable: (x = [q; v], dt, out, offset) writes -tau_g(q + dt v) into out[offset:offset + nv]."""

    def __init__(self, plant: MultibodyPlant):
        self._params = tree_parameters(plant)
        self._call = _gravity.gravity_compensation

    def __call__(self, x: np.ndarray, dt: float, out: np.ndarray, offset: int = 0) -> None:
        self._call(self._params, x, dt, out, offset)
