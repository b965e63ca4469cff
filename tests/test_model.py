"""The Adonis model: structure, de Leva parameters, symmetry, geometry, physics, limits, collisions."""

import math
import runpy

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from adonis_drake.app.cli import main
from adonis_drake.model import (
    BODY_NAMES,
    HANDS,
    JOINT_NAMES,
    LANDMARK_NAMES,
    MODEL_PATH,
    add_adonis,
    make_adonis_diagram,
    mirror_positions,
    positions_from_mapping,
)

G = 9.81

# de Leva (1996) male, scaled to 75 kg / 1.75 m, typed in from REFERENCE.md section 4:
# mass kg, CM distance from the proximal joint m, (Ixx AP, Iyy ML, Izz long) kg m^2 about the CM.
DE_LEVA = {
    "head": (5.21, 0.204 - 0.122, (0.0285, 0.0307, 0.0212)),
    "torso": (24.2, 0.227, (0.601, 0.444, 0.279)),
    "upper_arm": (2.03, 0.163, (0.0132, 0.0118, 0.0041)),
    "forearm": (1.22, 0.124, (0.0068, 0.0062, 0.0013)),
    "hand": (0.458, 0.069, (0.00136, 0.00090, 0.00055)),
}
UPPER_ARM_M, FOREARM_M = 0.283, 0.270
PALM_BELOW_WRIST_M = 0.05  # documented palm centre, model README
SHOULDER_W = np.array([0.0, -0.20, 1.10 + 0.33])  # right shoulder joint centre, world

EXPECTED_JOINTS = [
    "waist_flexion", "waist_lateral_bend", "waist_rotation",
    "neck_flexion", "neck_lateral_bend", "neck_rotation",
] + [f"{side}_{j}" for side in ("right", "left") for j in (
    "shoulder_flexion", "shoulder_abduction", "shoulder_rotation", "elbow_flexion",
    "wrist_pronation", "wrist_flexion", "wrist_deviation")]


@pytest.fixture(scope="module")
def adonis_and_context():
    diagram, adonis = make_adonis_diagram()
    context = diagram.CreateDefaultContext()
    return diagram, adonis, context


def test_sizes_and_names(adonis_and_context):
    _, adonis, _ = adonis_and_context
    plant = adonis.plant
    assert plant.num_positions() == 20
    assert plant.num_velocities() == 20
    assert plant.num_actuators() == 20
    assert list(JOINT_NAMES) == EXPECTED_JOINTS
    massive = [plant.get_body(i).name() for i in plant.GetBodyIndices(plant.GetModelInstanceByName("adonis"))
               if plant.get_body(i).default_mass() > 0 and plant.get_body(i).name() != "pelvis"]
    assert sorted(massive) == sorted(BODY_NAMES) and len(massive) == 8
    for name in EXPECTED_JOINTS:
        assert plant.HasJointNamed(name) and plant.HasJointActuatorNamed(name)
    for frame in ["right_palm", "left_palm", *LANDMARK_NAMES]:
        assert plant.HasFrameNamed(frame), frame


@pytest.mark.parametrize("body", BODY_NAMES)
def test_de_leva_mass_com_inertia(adonis_and_context, body):
    _, adonis, _ = adonis_and_context
    key = body.replace("right_", "").replace("left_", "")
    mass, com_dist, inertia = DE_LEVA[key]
    M = adonis.plant.GetBodyByName(body).default_spatial_inertia()
    assert M.get_mass() == pytest.approx(mass, rel=1e-9)
    # Trunk segments hang their CM above the proximal joint, arm segments below it.
    expected_com = np.array([0, 0, com_dist if key in ("head", "torso") else -com_dist])
    np.testing.assert_allclose(M.get_com(), expected_com, atol=1e-12)
    I_com = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    np.testing.assert_allclose(I_com, np.diag(inertia), rtol=1e-9, atol=1e-12)


def test_total_moving_mass(adonis_and_context):
    _, adonis, _ = adonis_and_context
    total = sum(adonis.plant.GetBodyByName(b).default_mass() for b in BODY_NAMES)
    assert total == pytest.approx(36.8, abs=0.05)  # REFERENCE.md: about 36.8 kg above the waist


def _palms(adonis, context, q):
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    adonis.plant.SetPositions(plant_context, q)
    return {h: adonis.palm_frame(h).CalcPoseInWorld(plant_context).translation().copy() for h in HANDS}


def test_mirrored_postures_give_mirrored_palms(adonis_and_context):
    _, adonis, context = adonis_and_context
    rng = np.random.default_rng(7)
    lo, hi = adonis.position_lower_limits(), adonis.position_upper_limits()
    flip = np.array([1.0, -1.0, 1.0])
    for _ in range(10):
        q = rng.uniform(lo, hi)
        p = _palms(adonis, context, q)
        p_mirror = _palms(adonis, context, mirror_positions(q))
        np.testing.assert_allclose(p_mirror["left"], flip * p["right"], atol=1e-9)
        np.testing.assert_allclose(p_mirror["right"], flip * p["left"], atol=1e-9)


def test_neutral_palms_hang_beside_hips(adonis_and_context):
    _, adonis, context = adonis_and_context
    p = _palms(adonis, context, np.zeros(20))
    arm = UPPER_ARM_M + FOREARM_M + PALM_BELOW_WRIST_M
    for hand, sign in (("right", -1), ("left", 1)):
        assert abs(p[hand][0]) < 1e-9
        assert sign * p[hand][1] > 0.15  # outside the 0.30 m wide torso
        assert p[hand][2] == pytest.approx(SHOULDER_W[2] - arm, abs=1e-9)
        hip = adonis.landmark_frame(f"{hand}_hip").CalcPoseInWorld(
            adonis.plant.GetMyContextFromRoot(context)).translation()
        assert abs(p[hand][2] - hip[2]) < 0.25 and abs(p[hand][1] - hip[1]) < 0.05


def test_shoulder_flexed_90_puts_palm_in_front_at_arm_length(adonis_and_context):
    _, adonis, context = adonis_and_context
    q = positions_from_mapping({"right_shoulder_flexion": 90.0}, degrees=True)
    p = _palms(adonis, context, q)["right"]
    arm = UPPER_ARM_M + FOREARM_M + PALM_BELOW_WRIST_M
    # The palm centre lies 1.5 cm medial of the arm's axis, on the palmar skin (hand 3 cm thick).
    np.testing.assert_allclose(p, SHOULDER_W + np.array([arm, 0.015, 0.0]), atol=1e-9)


def test_palm_normals_face_the_thighs_at_neutral(adonis_and_context):
    _, adonis, context = adonis_and_context
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    adonis.plant.SetPositions(plant_context, np.zeros(20))
    for hand, expected in (("right", [0, 1, 0]), ("left", [0, -1, 0])):
        z = adonis.palm_frame(hand).CalcPoseInWorld(plant_context).rotation().matrix()[:, 2]
        np.testing.assert_allclose(z, expected, atol=1e-9)


def test_positions_from_mapping_rejects_unknown_names():
    with pytest.raises(ValueError, match="right_elbow_flexion"):
        positions_from_mapping({"right_elbow": 10.0})
    q = positions_from_mapping({"left_elbow_flexion": 90.0}, degrees=True)
    assert q[JOINT_NAMES.index("left_elbow_flexion")] == pytest.approx(math.pi / 2)


def _continuous_plant_without_damping():
    """A continuous plant with joint damping off and no SceneGraph (so no contact forces)."""
    plant = MultibodyPlant(time_step=0.0)
    Parser(plant).AddModels(str(MODEL_PATH))
    for name in JOINT_NAMES:
        plant.GetJointByName(name).set_default_damping(0.0)
    plant.Finalize()
    return plant, plant


def test_released_arm_conserves_energy():
    diagram, plant = _continuous_plant_without_damping()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-7)
    context = simulator.get_mutable_context()
    pc = context
    plant.get_actuation_input_port().FixValue(pc, np.zeros(20))
    plant.SetPositions(pc, positions_from_mapping(
        {"right_shoulder_flexion": 80.0, "right_elbow_flexion": 40.0, "left_shoulder_abduction": 60.0},
        degrees=True))

    def energies():
        # Independent of Drake's energy functions: 1/2 v'Mv (M includes reflected inertia) and
        # the sum of m g z over the bodies' centres of mass.
        v = plant.GetVelocities(pc)
        kinetic = 0.5 * v @ plant.CalcMassMatrix(pc) @ v
        potential = 0.0
        for b in BODY_NAMES:
            body = plant.GetBodyByName(b)
            p_WBcm = body.EvalPoseInWorld(pc).multiply(body.CalcCenterOfMassInBodyFrame(pc))
            potential += body.default_mass() * G * p_WBcm[2]
        return kinetic, potential

    k0, u0 = energies()
    totals, kinetics = [], []
    for t in np.linspace(0.05, 1.0, 20):
        simulator.AdvanceTo(t)
        k, u = energies()
        totals.append(k + u)
        kinetics.append(k)
    # Relative to the energy that changes form (the swing's peak kinetic energy): the world-frame
    # potential energy of the whole torso would make 0.5% meaningless.
    assert max(kinetics) > 1.0  # it really swung (J)
    assert np.max(np.abs(np.array(totals) - (k0 + u0))) < 0.005 * max(kinetics)


def test_gravity_torque_matches_lever_arms(adonis_and_context):
    _, adonis, context = adonis_and_context
    plant_context = adonis.plant.GetMyMutableContextFromRoot(context)
    adonis.plant.SetPositions(plant_context, positions_from_mapping({"right_shoulder_flexion": 90.0}, degrees=True))
    tau_g = adonis.plant.CalcGravityGeneralizedForces(plant_context)
    # Arm horizontal forward: gravity pulls it toward negative flexion with m g (lever arm) summed
    # over upper arm, forearm and hand, lever arms from the de Leva CM distances.
    lever = 2.03 * 0.163 + 1.22 * (0.283 + 0.124) + 0.458 * (0.283 + 0.270 + 0.069)
    assert tau_g[JOINT_NAMES.index("right_shoulder_flexion")] == pytest.approx(-G * lever, rel=1e-9)
    # The elbow, straight along the gravity-normal plane, feels the forearm + hand moment.
    assert tau_g[JOINT_NAMES.index("right_elbow_flexion")] == pytest.approx(
        -G * (1.22 * 0.124 + 0.458 * (0.270 + 0.069)), rel=1e-9)


def test_discrete_plant_stops_elbow_at_limit():
    diagram, adonis = make_adonis_diagram()
    simulator = Simulator(diagram)
    pc = adonis.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    u = np.zeros(20)
    i = JOINT_NAMES.index("right_elbow_flexion")
    lower, upper = adonis.position_lower_limits()[i], adonis.position_upper_limits()[i]
    assert (math.degrees(lower), math.degrees(upper)) == pytest.approx((-5.0, 150.0))
    # Extension: nothing but the limit stops the forearm.
    u[i] = -20.0
    adonis.plant.get_actuation_input_port().FixValue(pc, u)
    simulator.AdvanceTo(0.5)
    assert adonis.plant.GetPositions(pc)[i] == pytest.approx(lower, abs=math.radians(0.5))
    # Flexion: the limit (or the hand meeting the upper arm just before it) stops it.
    u[i] = 30.0
    adonis.plant.get_actuation_input_port().FixValue(pc, u)
    peak = -np.inf
    for t in np.linspace(0.55, 1.5, 20):
        simulator.AdvanceTo(t)
        peak = max(peak, adonis.plant.GetPositions(pc)[i])
    assert math.radians(140.0) < peak <= upper + math.radians(0.5)


def test_neutral_pose_has_no_penetration_between_unfiltered_pairs(adonis_and_context):
    diagram, adonis, context = adonis_and_context
    adonis.plant.SetPositions(adonis.plant.GetMyMutableContextFromRoot(context), np.zeros(20))
    query = adonis.scene_graph.get_query_output_port().Eval(adonis.scene_graph.GetMyContextFromRoot(context))
    pairs = query.ComputeSignedDistancePairwiseClosestPoints(max_distance=0.05)
    inspector = query.inspector()
    names = {(inspector.GetName(p.id_A), inspector.GetName(p.id_B)) for p in pairs}
    for pair in pairs:
        assert pair.distance > 0, (inspector.GetName(pair.id_A), inspector.GetName(pair.id_B), pair.distance)
    # Adjacent bodies touch at their joints; the explicit filters must have removed them.
    flat = {n for ab in names for n in ab}
    for a, b in [("torso", "right_upper_arm"), ("right_forearm", "right_hand"), ("torso", "head")]:
        assert not any(a in x and b in y or b in x and a in y for x, y in names), (a, b)
    assert flat  # the forearms and hands are within 5 cm of the torso: some pairs are checked


def test_collision_filters_are_exactly_the_pairs_joined_by_a_joint(adonis_and_context):
    """Every collision geometry pair is filtered if and only if its bodies are the same or joined by
    a joint (through the massless links): arm-arm, hand-hip and hand-thigh pairs are all measured."""
    _, adonis, _ = adonis_and_context
    plant, inspector = adonis.plant, adonis.scene_graph.model_inspector()
    joined = {frozenset(("pelvis", "torso")), frozenset(("torso", "head"))}
    for side in ("right", "left"):
        joined |= {frozenset(("torso", f"{side}_upper_arm")), frozenset((f"{side}_upper_arm", f"{side}_forearm")),
                   frozenset((f"{side}_forearm", f"{side}_hand"))}
    geometries = [(g, plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name())
                  for g in inspector.GetAllGeometryIds(Role.kProximity)]
    assert {"pelvis"} <= {b for _, b in geometries}  # the hips and thighs have shapes
    for i, (a, body_a) in enumerate(geometries):
        for b, body_b in geometries[i + 1:]:
            expected = body_a == body_b or frozenset((body_a, body_b)) in joined
            assert inspector.CollisionFiltered(a, b) == expected, (inspector.GetName(a), inspector.GetName(b))


def test_committed_urdf_matches_generator():
    generator = runpy.run_path(str(MODEL_PATH.with_name("generate_adonis_urdf.py")))
    assert MODEL_PATH.read_text() == generator["make_urdf"](), "run models/generate_adonis_urdf.py"


def test_model_command_prints_table(capsys):
    assert main(["model"]) == 0
    out = capsys.readouterr().out
    assert "right_upper_arm" in out and "2.030" in out and "right_elbow_flexion" in out and "150" in out


def test_model_without_self_contact_has_no_collision_geometry_and_the_same_dynamics(adonis_and_context):
    """`self_contact=False` drops only the collision geometry: visuals, M(q) and g(q) are the full model's."""
    _, full, _ = adonis_and_context
    builder = DiagramBuilder()
    bare = add_adonis(builder, self_contact=False)
    assert full.plant.num_collision_geometries() >= 8
    assert bare.plant.num_collision_geometries() == 0
    visuals = [a.scene_graph.model_inspector().NumGeometriesWithRole(Role.kIllustration) for a in (bare, full)]
    assert visuals[0] == visuals[1] > 0
    c_full, c_bare = full.plant.CreateDefaultContext(), bare.plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    for _ in range(3):
        q = rng.uniform(-0.5, 0.5, 20)
        full.plant.SetPositions(c_full, q)
        bare.plant.SetPositions(c_bare, q)
        np.testing.assert_array_equal(bare.plant.CalcMassMatrix(c_bare), full.plant.CalcMassMatrix(c_full))
        np.testing.assert_array_equal(bare.plant.CalcGravityGeneralizedForces(c_bare),
                                      full.plant.CalcGravityGeneralizedForces(c_full))
