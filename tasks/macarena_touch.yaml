# The Macarena with touches: the hands land on the back of the head (7, 8), on the ribs (9, 10), on
# the hips (11-12), stay on the hips through the hip circles (13), and the palms meet in the clap (14). The
# standard dance (macarena_ik.yaml) keeps 1 cm between all parts instead; this one is the same dance
# otherwise: the same wording, durations and joint-space steps, its targets where the surfaces are.
#
# A `touch` names the body the palm lands on. The planner puts the palm on that body's surface
# nearest the target (within 3 cm of it), the hand's nearest part 5 mm into it so that the
# controllers press it there lightly (the forearm, thicker than the hand, lets the fingers or the
# heel of the palm touch first on a flat surface), and lets that pair meet only near there; every
# other pair keeps its 1 cm. Runs that touch simulate self-contact (their scenarios: plant:
# self_contact: true).
#   5-6: the right palm on the top of the left shoulder, then the left palm on the front of the right one;
#   7-8: the right hand's fingers on the back of the head, then the left hand's below them;
#   9-10: the right palm on the left ribs, then the left palm on the right ribs, its forearm over the right;
#   11-13: the side of the hips, 2 cm in from the standard dance's points (which are 4 cm off);
#   14: the palms meet 35 cm in front of the sternum.
name: macarena_touch
source: "Mataric, Zordan & Mason 1998, Section 4 (wording) and Figure 3 (torque-driven times); touches as danced"
steps:
  - id: 1
    description: Extend right arm straight out, palm down
    duration_s: 0.70
    do: !Posture
      hand: right
      joints_deg: {right_shoulder_flexion: 90, right_shoulder_abduction: 0, right_shoulder_rotation: 15,
                   right_elbow_flexion: 0, right_wrist_pronation: 75, right_wrist_flexion: 0,
                   right_wrist_deviation: 0}
      palm_normal: down
  - id: 2
    description: Extend left arm straight out, palm down
    duration_s: 0.57
    do: !Posture
      hand: left
      joints_deg: {left_shoulder_flexion: 90, left_shoulder_abduction: 0, left_shoulder_rotation: 15,
                   left_elbow_flexion: 0, left_wrist_pronation: 75, left_wrist_flexion: 0,
                   left_wrist_deviation: 0}
      palm_normal: down
  - id: 3
    description: Rotate right hand, palm up
    duration_s: 0.73
    do: !Posture
      hand: right
      joints_deg: {right_shoulder_flexion: 90, right_shoulder_abduction: 0, right_shoulder_rotation: -15,
                   right_elbow_flexion: 0, right_wrist_pronation: -75, right_wrist_flexion: 0,
                   right_wrist_deviation: 0}
      palm_normal: up
  - id: 4
    description: Rotate left hand, palm up
    duration_s: 0.53
    do: !Posture
      hand: left
      joints_deg: {left_shoulder_flexion: 90, left_shoulder_abduction: 0, left_shoulder_rotation: -15,
                   left_elbow_flexion: 0, left_wrist_pronation: -75, left_wrist_flexion: 0,
                   left_wrist_deviation: 0}
      palm_normal: up
  - id: 5
    description: Touch right hand to top of left shoulder
    duration_s: 0.57
    # The palm on the top of the left shoulder, 4 cm in front of and 5 cm inward from the landmark.
    do: !Reach {hand: right, landmark: left_shoulder_top, offset_T_m: [0.04, -0.05, 0.0], touch: torso}
  - id: 6
    description: Touch left hand to top of right shoulder
    duration_s: 0.90
    # The palm on the front of the right shoulder, below the right forearm that crosses the chest to
    # the left shoulder, at the torso's edge (12 cm in front of, 3 cm inward from and 8 cm below the
    # landmark): the top of the right shoulder leaves the left forearm no room over the right one.
    do: !Reach {hand: left, landmark: right_shoulder_top, offset_T_m: [0.12, 0.03, -0.08], touch: torso}
  - id: 7
    description: Touch right hand to the back of the head
    duration_s: 0.90
    # Fingers on the back of the head, 2 cm lower than the standard dance's point: from there the
    # force field's way down to the hip (11) brushed the left forearm.
    do: !Reach {hand: right, landmark: head_back, offset_T_m: [-0.01, -0.03, 0.03], touch: head}
  - id: 8
    description: Touch left hand to the back of the head
    duration_s: 0.70
    # Fingers on the back of the head below and left of the right hand's (6 cm left of and 3 cm
    # below the landmark): at the standard dance's point no way in from the shoulder was found.
    do: !Reach {hand: left, landmark: head_back, offset_T_m: [-0.01, 0.06, -0.03], touch: head}
  - id: 9
    description: Touch right hand to the left side of the ribs
    duration_s: 0.60
    do: !Reach {hand: right, landmark: left_ribs, offset_T_m: [0.01, 0.0, -0.06], touch: torso}
  - id: 10
    description: Touch left hand to the right side of the ribs
    duration_s: 0.67
    # Higher on the ribs than the standard dance's point (7 cm above the landmark): the left forearm
    # crosses over the right, whose upper arm covers the lower ribs' front corner. (10 cm above it,
    # the right palm of 11 found no way out from under the left forearm.)
    do: !Reach {hand: left, landmark: right_ribs, offset_T_m: [0.01, 0.0, 0.07], touch: torso}
  - id: 11
    description: Move right hand to the right hip
    # The paper's 0.30 s is too short for our path out around the belly (~0.5 m; the PD lags the
    # spline by 6.5 cm at 0.30 s); 0.60 s is the shortest in which the palm ends within 5 cm.
    duration_s: 0.60
    do: !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}
  - id: 12
    description: Move left hand to the left hip
    duration_s: 1.00
    do: !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}
  # The ending the paper left out ("the hip and whole-body subtasks at the end"), adapted to a
  # torso on a fixed pelvis: the hips cannot circle, so the trunk circles on them. The jump with a
  # quarter turn that ends each verse needs a free pelvis and is left out.
  - id: 13
    description: Hip circles, hands kept on the hips
    # Waist lateral bend and flexion in quadrature (a circle of the trunk over the pelvis), three
    # cycles at 0.5 Hz with half-cycle ramps, co-active with two held reaches (hands on the hips).
    duration_s: 6.0
    move_on: time
    do: !Together
      parts:
        - !Oscillate
          amplitudes_deg: {waist_lateral_bend: 8, waist_flexion: 8}
          phases_deg: {waist_flexion: 90}
          frequency_hz: 0.5
          cycles: 3
        - !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}
        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.0, 0.0], touch: pelvis}
  - id: 14
    description: Clap, both hands meeting in front of the chest
    # Two reaches together to one point, the palms facing each other (torso frame: +y is left),
    # each pressed into the other.
    duration_s: 1.0
    do: !Together
      parts:
        - !Reach {hand: right, landmark: sternum, offset_T_m: [0.35, 0.0, 0.0], palm_normal_T: [0, 1, 0],
                  touch: left_hand}
        - !Reach {hand: left, landmark: sternum, offset_T_m: [0.35, 0.0, 0.0], palm_normal_T: [0, -1, 0],
                  touch: right_hand}
