"""The compiled gravity compensation equals -tau_g(q) from Drake, at q or one step ahead, and
refuses what it cannot compute."""

import numpy as np
import pytest
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint

from adonis_drake import _gravity
from adonis_drake.gravity import GravityCompensation, tree_parameters
from adonis_drake.model import NUM_DOF


def test_gravity_compensation_matches_drake_at_random_states(adonis):
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    gravity = GravityCompensation(plant)
    rng = np.random.default_rng(11)
    for dt in (0.0, 1e-3):
        for _ in range(30):
            x = np.concatenate([rng.uniform(-2.0, 2.0, NUM_DOF), rng.uniform(-5.0, 5.0, NUM_DOF)])
            out = np.full(NUM_DOF + 3, np.nan)
            gravity(x, dt, out, 3)
            plant.SetPositions(context, x[:NUM_DOF] + dt * x[NUM_DOF:])
            expected = -plant.CalcGravityGeneralizedForces(context)
            assert np.max(np.abs(expected)) > 1.0  # a real load, not a trivial zero
            np.testing.assert_allclose(out[3:], expected, rtol=0, atol=1e-10)
            assert np.isnan(out[:3]).all()  # nothing written before the offset


def test_unsupported_joints_and_bad_input_are_refused(two_link_plant):
    def slider(a, b):
        return PrismaticJoint("slider", a.body_frame(), b.body_frame(), [1, 0, 0])

    def hinge(a, b):
        return RevoluteJoint("jb", a.body_frame(), b.body_frame(), [0, 1, 0])

    plant, _ = two_link_plant(slider, first_axis=(1, 0, 0))
    with pytest.raises(ValueError, match="'slider' is a prismatic joint"):
        tree_parameters(plant)
    plant, _ = two_link_plant(hinge, first_axis=(1, 0, 0))
    params, x, out = tree_parameters(plant), np.zeros(4), np.zeros(2)
    _gravity.gravity_compensation(params, x, 0.0, out, 0)
    with pytest.raises(ValueError, match="params"):
        _gravity.gravity_compensation(params[:-1], x, 0.0, out, 0)
    with pytest.raises(ValueError, match="outside x or out"):
        _gravity.gravity_compensation(params, x, 0.0, out, 1)
    with pytest.raises(ValueError, match="offset"):
        _gravity.gravity_compensation(params, x, 0.0, out, -1)
