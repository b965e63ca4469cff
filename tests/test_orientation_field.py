"""The rotational basis field of the orientation issue (law.turn_to, law.turn_torque) on a minimal
plant: one free hand-sized body without gravity, its palm frame the body frame, turned from rest by
the field's torque applied as the rotational part of an ExternallyAppliedSpatialForce.

Oracles: the rotation's angle and axis computed here from the rotation matrix by the trace and
skew-part formulas (not Drake's AngleAxis, which the law uses), the minimum-jerk bell
30 tau^2 (1 - tau)^2, and the target itself.
"""

import math

import numpy as np
import pytest
from oracles import angle_axis
from pydrake.common.cpp_param import List
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import Value
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, ExternallyAppliedSpatialForce_
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from adonis_drake.controllers.force_field import ForceFieldConfig
from adonis_drake.controllers.force_field.law import turn_to, turn_torque
from adonis_drake.evaluation.metrics import bell_correlation

LAW = ForceFieldConfig().turn_law()


class _TurnField(LeafSystem):
    """The rotational basis toward a fixed target on the hand, at every plant step (test harness)."""

    def __init__(self, plant, body, normal_W, thumb_W, Theta):
        super().__init__()
        self._plant, self._body = plant, body
        self._context = plant.CreateDefaultContext()
        self._target = (np.asarray(normal_W, float), None if thumb_W is None else np.asarray(thumb_W, float))
        self._Theta = Theta
        self._state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.DeclareAbstractOutputPort("spatial_forces", lambda: Value[List[ExternallyAppliedSpatialForce_[float]]](),
                                       self._calc)

    def torque(self, x: np.ndarray) -> np.ndarray:
        self._plant.SetPositionsAndVelocities(self._context, x)
        R_WB = self._body.body_frame().CalcPoseInWorld(self._context).rotation().matrix()
        w_WB = self._body.body_frame().CalcSpatialVelocityInWorld(self._context).rotational()
        axis, angle = turn_to(R_WB, *self._target)
        return turn_torque(w_WB, axis, angle, self._Theta, LAW)

    def _calc(self, context, output):
        force = ExternallyAppliedSpatialForce_[float]()
        force.body_index = self._body.index()
        force.p_BoBq_B = np.zeros(3)
        force.F_Bq_W = SpatialForce(self.torque(self._state.Eval(context)), np.zeros(3))
        output.set_value([force])


def _turn(R_start: RotationMatrix, normal_W, thumb_W=None, duration_s=2.0):
    """Turns the hand from rest at R_start toward the target: (times, rotations, angular velocities
    w_W, the field, the turn's angle Theta)."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=1e-3)
    # The model's hand: 0.458 kg, 8.5 x 3 x 18.9 cm (models/generate_adonis_urdf.py).
    inertia = UnitInertia.SolidBox(0.085, 0.03, 0.189)
    body = plant.AddRigidBody("hand", SpatialInertia(0.458, np.zeros(3), inertia))
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    plant.SetFreeBodyPose(context, body, RigidTransform(R_start, np.zeros(3)))
    Theta = turn_to(R_start.matrix(), normal_W, thumb_W)[1]
    field = builder.AddSystem(_TurnField(plant, body, normal_W, thumb_W, Theta))
    builder.Connect(plant.get_state_output_port(), field.get_input_port())
    builder.Connect(field.get_output_port(), plant.get_applied_spatial_force_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(root)
    plant.SetFreeBodyPose(plant_context, body, RigidTransform(R_start, np.zeros(3)))
    times, rotations, speeds = [], [], []
    for k in range(round(duration_s / 1e-3) + 1):
        simulator.AdvanceTo(k * 1e-3)
        times.append(k * 1e-3)
        rotations.append(body.body_frame().CalcPoseInWorld(plant_context).rotation().matrix())
        speeds.append(body.body_frame().CalcSpatialVelocityInWorld(plant_context).rotational())
    return np.array(times), rotations, np.array(speeds), field, Theta


@pytest.mark.oracle
@pytest.mark.parametrize("thumb", [None, [0.0, 1.0, 0.0]])
def test_a_palm_turn_from_rest_converges_with_a_bell_of_angular_speed_and_no_overshoot(thumb):
    """Palm normal from +x to straight down (120 deg away), with and without a thumb direction:
    the normal ends on the target, the angular speed is a minimum-jerk bell (correlation >= 0.9)
    and the palm passes the target by no more than 5 deg."""
    R_start = RotationMatrix.MakeYRotation(math.pi / 2) @ RotationMatrix.MakeZRotation(0.3)  # normal +x
    target = np.array([-math.sin(math.radians(30)), 0.0, -math.cos(math.radians(30))])
    times, rotations, speeds, _, Theta = _turn(R_start, target, thumb)
    normals = np.array([R[:, 2] for R in rotations])
    error_deg = np.degrees(np.arccos(np.clip(normals @ target, -1.0, 1.0)))
    assert math.degrees(Theta) > 60.0
    assert error_deg[-1] < 1.0, error_deg[-1]
    # Overshoot: the normal's angle past the target, measured along the turn from the start.
    start = normals[0]
    along = np.degrees(np.arccos(np.clip(normals @ start, -1.0, 1.0)))
    total = math.degrees(math.acos(float(np.clip(start @ target, -1.0, 1.0))))
    assert along.max() - total < 5.0, (along.max(), total)
    moving = np.flatnonzero(error_deg > 0.01 * error_deg[0])  # the turn, to 1% of the way left
    span = slice(0, moving[-1] + 1)
    assert bell_correlation(times[span], speeds[span]) >= 0.9, bell_correlation(times[span], speeds[span])


@pytest.mark.oracle
def test_the_torque_is_the_formula_at_a_few_states():
    """tau = c_r (a g(theta) - w) with the rotation's axis and angle by the trace formula, g the
    bell at the remaining fraction theta / Theta (a thumb target: the full frame), at random states."""
    R_start = RotationMatrix.MakeXRotation(0.4)
    normal, thumb = np.array([0.0, 0.6, -0.8]), np.array([1.0, 0.0, 0.0])
    _, _, _, field, Theta = _turn(R_start, normal, thumb, duration_s=0.0)
    x_axis = thumb - (thumb @ normal) * normal
    x_axis /= np.linalg.norm(x_axis)
    R_target = np.column_stack([x_axis, np.cross(normal, x_axis), normal])
    rng = np.random.default_rng(2)
    for _ in range(4):
        q_WB = rng.normal(size=4)
        q_WB /= np.linalg.norm(q_WB)
        w = rng.normal(0.0, 2.0, 3)
        x = np.concatenate([q_WB, np.zeros(3), w, np.zeros(3)])  # free body: quaternion, position, w_W, v_W
        R = RotationMatrix(Quaternion(q_WB)).matrix()
        axis, angle = angle_axis(R_target @ R.T)
        rho = min(angle / Theta, 1.0)
        lo, hi = 0.0, 1.0
        for _ in range(60):  # invert 1 - rho = 10 t^3 - 15 t^4 + 6 t^5 by bisection
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if 10 * mid**3 - 15 * mid**4 + 6 * mid**5 < 1 - rho else (lo, mid)
        tau = 0.5 * (lo + hi)
        bell = Theta / LAW.reach_time_s * max(30 * tau**2 * (1 - tau) ** 2, LAW.bell_floor * 1.875)
        expected = LAW.gain * (axis * min(LAW.final_gain_per_s * angle, bell) - w)
        np.testing.assert_allclose(field.torque(x), expected, rtol=3e-3, atol=1e-9)
