"""Writes models/adonis.urdf: the Adonis torso, generated so the two sides stay exact mirrors.

Run `python models/generate_adonis_urdf.py` after changing a number here; a test checks that the
committed URDF equals this script's output, so the two never drift apart.

World frame: x forward, y to the subject's left, z up (Drake's convention). Every segment is
aligned with the world axes in the zero configuration (upright, arms hanging, palms facing the
thighs), so each inertia's principal axes are the link frame's axes:
x antero-posterior (AP), y medio-lateral (ML), z longitudinal.

Segment parameters: de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment inertia
parameters", J Biomech 29:1223-1230, male, scaled to 75 kg and 1.75 m (REFERENCE.md section 4).
Joint ranges: Norkin & White (AAOS column); neck and lumbar from standard tables (REFERENCE.md 4).
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

# Height of the waist joint (omphalion, navel) above the floor, m. With the de Leva trunk and
# head lengths this puts the shoulder joint centres at 1.43 m and the vertex at 1.69 m.
WAIST_HEIGHT_M = 1.10
# Torso above the waist (upper + middle trunk, de Leva): navel to cervicale.
TORSO_LENGTH_M = 0.388
TORSO_MASS_KG = 24.2
TORSO_COM_ABOVE_WAIST_M = 0.227
TORSO_INERTIA = (0.601, 0.444, 0.279)  # Ixx (AP), Iyy (ML), Izz (long), kg m^2 about the CM.
# Head + neck (de Leva): 0.204 m long, CM 0.122 m below the vertex.
HEAD_LENGTH_M = 0.204
HEAD_MASS_KG = 5.21
HEAD_COM_FROM_VERTEX_M = 0.122
HEAD_INERTIA = (0.0285, 0.0307, 0.0212)
UPPER_ARM_LENGTH_M = 0.283
UPPER_ARM_MASS_KG = 2.03
UPPER_ARM_COM_M = 0.163
UPPER_ARM_INERTIA = (0.0132, 0.0118, 0.0041)
FOREARM_LENGTH_M = 0.270
FOREARM_MASS_KG = 1.22
FOREARM_COM_M = 0.124
FOREARM_INERTIA = (0.0068, 0.0062, 0.0013)
HAND_LENGTH_M = 0.189  # wrist to fingertip; 0.087 m wrist to the third knuckle.
HAND_MASS_KG = 0.458
HAND_COM_M = 0.069
HAND_INERTIA = (0.00136, 0.00090, 0.00055)
# Shoulder joint centres: half of the 0.38-0.42 m biacromial joint spacing, 0.33 m above the
# waist (REFERENCE.md 4); the shoulder top (acromion) is 5.5 cm above the joint centre.
SHOULDER_HALF_WIDTH_M = 0.20
SHOULDER_HEIGHT_ABOVE_WAIST_M = 0.33
# Palm centre: halfway from the wrist to the knuckles, on the palmar skin of a 3 cm thick hand.
PALM_CENTRE_BELOW_WRIST_M = 0.05
HAND_THICKNESS_M = 0.03
HAND_WIDTH_M = 0.085
# The face, visual only (no mass, no collision): two eyes and a nose on the head's sphere, so a
# picture shows where the head looks. The gaze starts between the eyes, EYES_AHEAD_M in front of
# the neck's axis, and looks along the head frame's +x.
EYES_AHEAD_M = 0.09
EYES_ABOVE_CENTRE_M = 0.02
EYES_APART_M = 0.065
EYE_RADIUS_M = 0.015
NOSE_RADIUS_M = 0.014

# Collision shapes (hand-sized to the segment lengths; used for contact and clearance).
TORSO_BOX_M = (0.20, 0.30, 0.38)  # depth (x), width (y), height (z); base at the waist.
HEAD_SPHERE_RADIUS_M = 0.10
PELVIS_BOX_M = (0.20, 0.32, 0.16)  # depth, width (the hips' outer faces), height below the waist
THIGH_RADIUS_M = 0.065
UPPER_ARM_RADIUS_M = 0.045
FOREARM_RADIUS_M = 0.035  # from the elbow to mid-forearm
WRIST_RADIUS_M = 0.025  # a real wrist's: from mid-forearm to the wrist, where the capsule ends

# Effort limits, N m: of the order of adult peak isometric joint torques.
EFFORT_NM = {"waist": 300.0, "neck": 60.0, "shoulder": 120.0, "elbow": 80.0, "wrist": 20.0}
# Light viscous joint damping, N m s/rad: stands in for passive tissue damping so that an
# unservoed joint does not ring forever; small against the controllers' kd (see README).
DAMPING_NMS = {"waist": 1.0, "neck": 0.2, "shoulder": 0.2, "elbow": 0.1, "wrist": 0.02}
# Reflected inertia on the shoulder joints, kg m^2. The shoulder's flexion-abduction-rotation
# chart is singular with the arm pointing along the medio-lateral axis (abduction +-90 deg), where
# the massless links would make the mass matrix singular; 0.002 kg m^2 keeps it invertible and is
# under 0.5% of the arm's inertia about the shoulder (3% about its long axis with the elbow bent).
REFLECTED_INERTIA_KGM2 = {"shoulder": 0.002}


@dataclass(frozen=True)
class Dof:
    """One revolute DOF: name, axis in the parent frame (right side / centre), limits in degrees."""

    name: str
    axis: tuple[float, float, float]
    lower_deg: float
    upper_deg: float
    group: str
    positive: str  # what a positive angle does, for the docs


# Axes are written for the right side. Mirroring a rotation through the sagittal plane (y -> -y)
# keeps rotations about y and negates those about x and z, so the left side flips x and z axes
# and the same angle gives the mirrored posture.
WAIST = [
    Dof("waist_flexion", (0, 1, 0), -30, 75, "waist", "bends the trunk forward"),
    Dof("waist_lateral_bend", (1, 0, 0), -35, 35, "waist", "bends the trunk to the right"),
    Dof("waist_rotation", (0, 0, 1), -35, 35, "waist", "turns the trunk to the left"),
]
NECK = [
    Dof("neck_flexion", (0, 1, 0), -63, 64, "neck", "nods the chin down"),
    Dof("neck_lateral_bend", (1, 0, 0), -49, 49, "neck", "tilts the head to the right"),
    Dof("neck_rotation", (0, 0, 1), -80, 80, "neck", "turns the face to the left"),
]
SHOULDER = [
    Dof("shoulder_flexion", (0, -1, 0), -60, 180, "shoulder", "raises the arm forward"),
    Dof("shoulder_abduction", (-1, 0, 0), -50, 180, "shoulder", "raises the arm sideways, out"),
    Dof("shoulder_rotation", (0, 0, 1), -90, 90, "shoulder", "rotates the arm internally"),
]
# AAOS elbow range is 0-150 deg; 5 deg of hyperextension (common in adults) keeps the neutral
# pose off the limit, where SAP would otherwise carry an active limit constraint every step.
ELBOW = [Dof("elbow_flexion", (0, -1, 0), -5, 150, "elbow", "bends the elbow")]
WRIST = [
    Dof("wrist_pronation", (0, 0, 1), -80, 80, "wrist", "pronates the forearm (palm backward)"),
    Dof("wrist_flexion", (1, 0, 0), -70, 80, "wrist", "flexes the wrist toward the palm"),
    Dof("wrist_deviation", (0, -1, 0), -30, 20, "wrist", "deviates the hand radially (thumb)"),
]


def _mirror_axis(axis: tuple[float, float, float], side: str) -> tuple[float, float, float]:
    if side == "right" or side == "":
        return axis
    return (-axis[0], axis[1], -axis[2])


def _f(x: float) -> str:
    """Formats a float compactly and without '-0'."""
    s = f"{x:.12g}"
    return "0" if s in ("-0", "0") else s


def _v(v) -> str:
    return " ".join(_f(float(x)) for x in v)


FOREARM_TAPER_COMMENT = (
    "    <!-- The forearm tapers: 3.5 cm radius from the elbow to mid-forearm, 2.5 cm (a wrist's) from\n"
    "         there to the wrist, where its capsule ends. A flat clap and a hand on the other shoulder\n"
    "         need the thinner wrist (docs/touch.md). -->\n")


def _inertial(mass: float, com_z: float, inertia: tuple[float, float, float]) -> str:
    ixx, iyy, izz = inertia
    return (
        f'    <inertial>\n      <origin xyz="0 0 {_f(com_z)}"/>\n      <mass value="{_f(mass)}"/>\n'
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>\n'
        "    </inertial>\n"
    )


def _material(name: str) -> str:
    colours = {"skin": "0.87 0.72 0.60 1", "shirt": "0.20 0.45 0.75 1", "trousers": "0.15 0.15 0.2 1",
               "palm": "0.80 0.25 0.25 1", "eyes": "0.10 0.10 0.12 1"}
    return f'<material name="{name}"><color rgba="{colours[name]}"/></material>'


def _visual(geometry: str, xyz=(0, 0, 0), rpy=(0, 0, 0), material: str = "skin") -> str:
    return (
        f'    <visual>\n      <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>\n'
        f"      <geometry>{geometry}</geometry>\n      {_material(material)}\n    </visual>\n"
    )


def _collision(name: str, geometry: str, xyz=(0, 0, 0), rpy=(0, 0, 0)) -> str:
    return (
        f'    <collision name="{name}">\n      <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>\n'
        f"      <geometry>{geometry}</geometry>\n    </collision>\n"
    )


def _box(size) -> str:
    return f'<box size="{_v(size)}"/>'


def _capsule(radius: float, length: float) -> str:
    return f'<drake:capsule radius="{_f(radius)}" length="{_f(length)}"/>'


def _link(name: str, body: str = "") -> str:
    return f'  <link name="{name}">\n{body}  </link>\n'


def _revolute(dof: Dof, name: str, parent: str, child: str, xyz, side: str) -> str:
    lo, hi = math.radians(dof.lower_deg), math.radians(dof.upper_deg)
    reflected = REFLECTED_INERTIA_KGM2.get(dof.group, 0.0)
    rotor = f'<drake:rotor_inertia value="{_f(reflected)}"/>' if reflected else ""
    return (
        f"  <!-- {name}: positive {dof.positive}; range {dof.lower_deg:g} to {dof.upper_deg:g} deg -->\n"
        f'  <joint name="{name}" type="revolute">\n'
        f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
        f'    <origin xyz="{_v(xyz)}" rpy="0 0 0"/>\n'
        f'    <axis xyz="{_v(_mirror_axis(dof.axis, side))}"/>\n'
        f'    <limit lower="{_f(lo)}" upper="{_f(hi)}" effort="{_f(EFFORT_NM[dof.group])}" velocity="20"/>\n'
        f'    <dynamics damping="{_f(DAMPING_NMS[dof.group])}"/>\n'
        "  </joint>\n"
        f'  <transmission name="{name}_transmission">\n'
        "    <type>transmission_interface/SimpleTransmission</type>\n"
        f'    <joint name="{name}"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>\n'
        f'    <actuator name="{name}"><mechanicalReduction>1</mechanicalReduction>{rotor}</actuator>\n'
        "  </transmission>\n"
    )


def _three_dof(dofs, prefix: str, parent: str, child: str, xyz, side: str) -> str:
    """Three revolute joints through two massless links, joint centres coincident at xyz."""
    out = []
    links = [parent, f"{prefix}{dofs[0].name}_link", f"{prefix}{dofs[1].name}_link", child]
    for i, dof in enumerate(dofs):
        if i < 2:
            out.append(f"  <!-- massless link between the {prefix}{dofs[i].name} and "
                       f"{prefix}{dofs[i + 1].name} axes -->\n")
            out.append(_link(links[i + 1]))
        out.append(_revolute(dof, prefix + dof.name, links[i], links[i + 1],
                             xyz if i == 0 else (0, 0, 0), side))
    return "".join(out)


def _arm(side: str) -> str:
    s = -1.0 if side == "right" else 1.0
    p = f"{side}_"
    out = [f"\n  <!-- ================= {side} arm ================= -->\n"]
    out.append(_three_dof(SHOULDER, p, "torso", f"{p}upper_arm",
                          (0, s * SHOULDER_HALF_WIDTH_M, SHOULDER_HEIGHT_ABOVE_WAIST_M), side))
    ua = UPPER_ARM_LENGTH_M
    out.append(_link(f"{p}upper_arm",
                     _inertial(UPPER_ARM_MASS_KG, -UPPER_ARM_COM_M, UPPER_ARM_INERTIA)
                     + _visual(_capsule(UPPER_ARM_RADIUS_M, ua), (0, 0, -ua / 2), material="shirt")
                     + _collision(f"{p}upper_arm", _capsule(UPPER_ARM_RADIUS_M, ua - 0.02),
                                  (0, 0, -ua / 2))))
    out.append(_revolute(ELBOW[0], p + ELBOW[0].name, f"{p}upper_arm", f"{p}forearm", (0, 0, -ua), side))
    fa = FOREARM_LENGTH_M
    # The forearm tapers: a capsule from the elbow to mid-forearm and a thinner one from there to
    # the wrist, where it ends (one 3.5 cm capsule to 2 cm past the wrist left no flat clap).
    forearm = _capsule(FOREARM_RADIUS_M, fa / 2 - 0.015), (0, 0, -(fa / 2 - 0.015) / 2 - 0.015)
    wrist = _capsule(WRIST_RADIUS_M, fa / 2 - WRIST_RADIUS_M), (0, 0, -(fa / 2 + (fa / 2 - WRIST_RADIUS_M) / 2))
    out.append(_link(f"{p}forearm",
                     _inertial(FOREARM_MASS_KG, -FOREARM_COM_M, FOREARM_INERTIA)
                     + FOREARM_TAPER_COMMENT + _visual(*forearm) + _visual(*wrist)
                     + _collision(f"{p}forearm", *forearm) + _collision(f"{p}wrist", *wrist)))
    out.append(_three_dof(WRIST, p, f"{p}forearm", f"{p}hand", (0, 0, -fa), side))
    # The hand is a flat box: thickness along y (the palm faces the thigh at zero), width along x.
    hand_box = _box((HAND_WIDTH_M, HAND_THICKNESS_M, HAND_LENGTH_M - 0.01))
    hand_centre = (0, 0, -(HAND_LENGTH_M - 0.01) / 2 - 0.005)
    # Graphics only: a red pad on the palm (palm up and palm down look different in every picture)
    # and a thumb on the +x side, pointing down along the hand.
    palm_pad = _box((HAND_WIDTH_M - 0.01, 0.004, HAND_LENGTH_M - 0.03))
    pad_centre = (0, -s * (HAND_THICKNESS_M / 2 + 0.002), hand_centre[2])
    thumb_centre = (HAND_WIDTH_M / 2 + 0.01, -s * 0.005, -0.05)
    out.append(_link(f"{p}hand",
                     _inertial(HAND_MASS_KG, -HAND_COM_M, HAND_INERTIA)
                     + _visual(hand_box, hand_centre)
                     + _visual(palm_pad, pad_centre, material="palm")
                     + _visual(_capsule(0.011, 0.045), thumb_centre, (0, 0.5 * s, 0))
                     + _collision(f"{p}hand", hand_box, hand_centre)))
    # Palm frame: origin at the palm centre on the palmar skin; +z is the palm normal (pointing
    # out of the palm) and +x points to the thumb side. At zero the right palm faces +y (toward
    # the body), the left palm faces -y, and both thumbs point forward (+x).
    palm_y = -s * HAND_THICKNESS_M / 2
    roll = -math.pi / 2 if side == "right" else math.pi / 2
    out.append(f'  <!-- {side}_palm: origin at the palm centre; +z is the palm normal (out of the palm) -->\n'
               f'  <frame name="{p}palm" link="{p}hand" xyz="0 {_f(palm_y)} {_f(-PALM_CENTRE_BELOW_WRIST_M)}" '
               f'rpy="{_f(roll)} 0 0"/>\n')
    return "".join(out)


def make_urdf() -> str:
    """Returns the URDF text of Adonis."""
    tx, ty, tz = TORSO_BOX_M
    head_z = HEAD_LENGTH_M - HEAD_COM_FROM_VERTEX_M  # CM above the neck joint (cervicale).
    head_centre_z = HEAD_LENGTH_M - HEAD_SPHERE_RADIUS_M
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- GENERATED by models/generate_adonis_urdf.py: edit that script, not this file.\n"
        "     Adonis (Mataric, Zordan & Mason 1998): a 20-DOF human torso on a fixed pelvis.\n"
        "     Masses, CMs and inertias: de Leva (1996) male, scaled to 75 kg and 1.75 m.\n"
        "     Joint ranges: Norkin & White (AAOS); neck and lumbar from standard tables.\n"
        "     Frames: x forward, y left, z up; zero configuration = upright, arms hanging,\n"
        "     palms facing the thighs (forearm mid-way between pronation and supination). -->\n",
        '<robot name="adonis" xmlns:drake="http://drake.mit.edu">\n',
        '  <link name="world"/>\n',
        '  <joint name="pelvis_weld" type="fixed">\n    <parent link="world"/>\n    <child link="pelvis"/>\n'
        f'    <origin xyz="0 0 {_f(WAIST_HEIGHT_M)}"/>\n  </joint>\n',
        "  <!-- The pelvis is welded to the world; it and the legs are static (no dynamics). Hips and\n"
        "       thighs have collision shapes, so a hand on the hip is measured against them. -->\n",
        _link("pelvis",
              _visual(_box(PELVIS_BOX_M), (0, 0, -PELVIS_BOX_M[2] / 2), material="trousers")
              + _collision("pelvis", _box(PELVIS_BOX_M), (0, 0, -PELVIS_BOX_M[2] / 2))
              + "".join(_visual(_capsule(THIGH_RADIUS_M, 0.86), (0, y, -0.12 - 0.43 - 0.0), material="trousers")
                        + _collision(f"{side}_thigh", _capsule(THIGH_RADIUS_M, 0.40), (0, y, -0.12 - 0.20))
                        + _visual(_box((0.25, 0.10, 0.06)), (0.06, y, -WAIST_HEIGHT_M + 0.03),
                                  material="trousers")
                        for side, y in (("left", 0.09), ("right", -0.09)))),
        '  <frame name="right_hip" link="pelvis" xyz="0 -0.17 -0.06" rpy="0 0 0"/>\n',
        '  <frame name="left_hip" link="pelvis" xyz="0 0.17 -0.06" rpy="0 0 0"/>\n',
        "\n  <!-- ================= waist ================= -->\n",
        _three_dof(WAIST, "", "pelvis", "torso", (0, 0, 0), ""),
        _link("torso",
              _inertial(TORSO_MASS_KG, TORSO_COM_ABOVE_WAIST_M, TORSO_INERTIA)
              + _visual(_box(TORSO_BOX_M), (0, 0, tz / 2), material="shirt")
              + _collision("torso", _box(TORSO_BOX_M), (0, 0, tz / 2))),
        # Landmarks the dance touches, on the skin surface of the torso collision box.
        f'  <frame name="right_shoulder_top" link="torso" xyz="0 {_f(-0.18)} {_f(tz + 0.005)}" rpy="0 0 0"/>\n',
        f'  <frame name="left_shoulder_top" link="torso" xyz="0 {_f(0.18)} {_f(tz + 0.005)}" rpy="0 0 0"/>\n',
        # Ribs: on the front of the rib cage at its outer edge, where the hand of an arm crossed in
        # front of the body lands (the box's flat side leaves a forearm no way around its corner).
        f'  <frame name="right_ribs" link="torso" xyz="{_f(tx / 2)} -0.13 0.17" rpy="0 0 0"/>\n',
        f'  <frame name="left_ribs" link="torso" xyz="{_f(tx / 2)} 0.13 0.17" rpy="0 0 0"/>\n',
        # Sternum: the front of the chest on the midline, a landmark for two-hand goals (the clap).
        f'  <frame name="sternum" link="torso" xyz="{_f(tx / 2)} 0 0.28" rpy="0 0 0"/>\n',
        "\n  <!-- ================= neck ================= -->\n",
        _three_dof(NECK, "", "torso", "head", (0, 0, TORSO_LENGTH_M), ""),
        _link("head",
              _inertial(HEAD_MASS_KG, head_z, HEAD_INERTIA)
              + _visual(f'<sphere radius="{_f(HEAD_SPHERE_RADIUS_M)}"/>', (0, 0, head_centre_z))
              + _visual('<cylinder radius="0.05" length="0.06"/>', (0, 0, 0.0))
              + "".join(_visual(f'<sphere radius="{_f(EYE_RADIUS_M)}"/>', (EYES_AHEAD_M, y,
                                                                          head_centre_z + EYES_ABOVE_CENTRE_M),
                                material="eyes") for y in (-EYES_APART_M / 2, EYES_APART_M / 2))
              + _visual(f'<sphere radius="{_f(NOSE_RADIUS_M)}"/>', (HEAD_SPHERE_RADIUS_M, 0, head_centre_z))
              + _collision("head", f'<sphere radius="{_f(HEAD_SPHERE_RADIUS_M)}"/>', (0, 0, head_centre_z))),
        f'  <frame name="head_back" link="head" xyz="{_f(-HEAD_SPHERE_RADIUS_M)} 0 {_f(head_centre_z)}" '
        'rpy="0 0 0"/>\n',
        "  <!-- between the eyes, looking along +x: the gaze's origin and direction -->\n"
        f'  <frame name="eyes" link="head" xyz="{_f(EYES_AHEAD_M)} 0 {_f(head_centre_z + EYES_ABOVE_CENTRE_M)}" '
        'rpy="0 0 0"/>\n',
        _arm("right"),
        _arm("left"),
        "\n  <!-- Adjacent bodies with mass are joined through massless links, which defeats Drake's\n"
        "       automatic filter of adjacent bodies; filter those pairs here (REFERENCE.md 5). -->\n",
    ]
    pairs = [("pelvis", "torso"), ("torso", "head")]
    for side in ("right", "left"):
        pairs += [("torso", f"{side}_upper_arm"), (f"{side}_upper_arm", f"{side}_forearm"),
                  (f"{side}_forearm", f"{side}_hand")]
    for a, b in pairs:
        group = f"adjacent_{a}_{b}"
        out.append(f'  <drake:collision_filter_group name="{group}">\n'
                   f'    <drake:member link="{a}"/>\n    <drake:member link="{b}"/>\n'
                   f'    <drake:ignored_collision_filter_group name="{group}"/>\n'
                   "  </drake:collision_filter_group>\n")
    out.append("</robot>\n")
    return "".join(out)


URDF_PATH = pathlib.Path(__file__).with_name("adonis.urdf")

if __name__ == "__main__":
    URDF_PATH.write_text(make_urdf())
    print(f"wrote {URDF_PATH}")
