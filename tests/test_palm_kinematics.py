"""The compiled palm kinematics equal Drake's own, and refuse what they cannot compute."""

import numpy as np
import pytest
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint

from adonis_drake import _palm_kinematics
from adonis_drake.model import HANDS, NUM_DOF
from adonis_drake.palm_kinematics import PalmKinematics, chain_parameters


def test_palm_positions_and_velocities_match_drake_at_random_states(adonis):
    plant = adonis.plant
    context = plant.CreateDefaultContext()
    frames = [adonis.palm_frame(hand) for hand in HANDS]
    kinematics = PalmKinematics(plant, frames)
    rng = np.random.default_rng(7)
    for _ in range(50):
        x = np.concatenate([rng.uniform(-2.0, 2.0, NUM_DOF), rng.uniform(-5.0, 5.0, NUM_DOF)])
        plant.SetPositionsAndVelocities(context, x)
        p_W, v_W = kinematics(x)
        for i, frame in enumerate(frames):
            np.testing.assert_allclose(p_W[i], frame.CalcPoseInWorld(context).translation(), rtol=0, atol=1e-12)
            np.testing.assert_allclose(v_W[i], frame.CalcSpatialVelocityInWorld(context).translational(),
                                       rtol=0, atol=1e-11)


def test_an_unsupported_joint_is_named(two_link_plant):
    plant, b = two_link_plant(lambda a, b: PrismaticJoint("slider", a.body_frame(), b.body_frame(), [1, 0, 0]))
    with pytest.raises(ValueError, match="'slider' is a prismatic joint"):
        chain_parameters(plant, [b.body_frame()])


def test_malformed_input_is_refused(two_link_plant):
    plant, b = two_link_plant(lambda a, b: RevoluteJoint("jb", a.body_frame(), b.body_frame(), [0, 1, 0]))
    params = chain_parameters(plant, [b.body_frame()])
    x = np.zeros(plant.num_multibody_states())
    assert len(_palm_kinematics.point_kinematics(params, x)) == 2
    with pytest.raises(ValueError, match="truncated"):
        _palm_kinematics.point_kinematics(params[:-4], x)
    with pytest.raises(ValueError, match="outside x"):
        _palm_kinematics.point_kinematics(params, x[:2])
