# The Macarena as Matarić, Zordan & Mason (1998, Section 4) specify it: 12 subtasks, the first
# four in joint space, the rest as Cartesian palm targets at landmarks of the body. Nominal
# durations are the paper's torque-driven times (Figure 3), s, except subtask 11 (see there). Cartesian offsets (torso frame, m)
# put the palm centre 2 cm off the skin, so that a reached goal is a touch, not a push.
#
# This copy of tasks/macarena.yaml is the dance both standard scenarios dance, for key postures
# planned by InverseKinematics (planning/ik_postures.py), which keep 1 cm between every pair of body
# parts. Where the second hand would have to share a place with the first, its target moves (and
# the first's with it):
#   5-6: the front of the top of the shoulder (12 cm forward, 5 cm in), where crossed forearms fit;
#        from the shoulder top itself Adonis's shoulder (no scapula) leaves no room for the second arm;
#   7-8: the right hand above, the left below, on the back of the head (two hands cannot lie flat
#        at one point);
#   9-10: the right hand below, the left above, on the ribs (arms crossed one over the other).
#
# Written in motor primitives (adonis_drake/tasks/primitives.py): a sequence of steps, each a
# !Posture (joint targets, subtasks 1-4) or a !Reach (a palm to a landmark + offset, 5-12). It
# compiles to the same dance as the subtask format (tests/golden/macarena_ik_subtasks.yaml, the
# file as it was; a test checks they are equal).
name: macarena_ik
source: "Mataric, Zordan & Mason 1998, Section 4 (wording) and Figure 3 (torque-driven times)"
steps:
  - id: 1
    description: Extend right arm straight out, palm down
    duration_s: 0.70
    do: !Posture
      hand: right
      # Arm horizontal in front; 75 deg of pronation (5 deg inside its limit) plus 15 deg of
      # internal rotation turns the palm from facing the body to facing the floor.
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
      # 75 deg of supination (5 deg inside its limit) plus 15 deg of external rotation: palm up.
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
    do: !Reach {hand: right, landmark: left_shoulder_top, offset_T_m: [0.12, -0.05, 0.02]}
  - id: 6
    description: Touch left hand to top of right shoulder
    # The paper's 0.47 s is too short for our path over the right forearm, which crosses the chest
    # (the joint-space path is ~3x subtask 5's): at 0.47 s the hand's squared jerk is 2e7 m^2/s^5
    # (with gravity feedforward alone the PD lagged 19 deg and the hand cut into the chest).
    duration_s: 0.90
    do: !Reach {hand: left, landmark: right_shoulder_top, offset_T_m: [0.12, 0.05, 0.02]}
  - id: 7
    description: Touch right hand to the back of the head
    duration_s: 0.90
    do: !Reach {hand: right, landmark: head_back, offset_T_m: [-0.01, -0.03, 0.05]}
  - id: 8
    description: Touch left hand to the back of the head
    duration_s: 0.70
    do: !Reach {hand: left, landmark: head_back, offset_T_m: [-0.01, 0.03, -0.05]}
  - id: 9
    description: Touch right hand to the left side of the ribs
    duration_s: 0.60
    do: !Reach {hand: right, landmark: left_ribs, offset_T_m: [0.04, 0.0, -0.06]}
  - id: 10
    description: Touch left hand to the right side of the ribs
    duration_s: 0.67
    do: !Reach {hand: left, landmark: right_ribs, offset_T_m: [0.04, 0.0, 0.06]}
  - id: 11
    description: Move right hand to the right hip
    # The paper's 0.30 s is too short for our path out around the belly (~0.5 m; the PD lags the
    # spline by 6.5 cm at 0.30 s); 0.60 s is the shortest in which the palm ends within 5 cm.
    duration_s: 0.60
    do: !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]}
  - id: 12
    description: Move left hand to the left hip
    duration_s: 1.00
    do: !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}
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
        - !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]}
        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.02, 0.0]}
  - id: 14
    description: Clap, both hands meeting in front of the chest
    # Two reaches together, the palms facing each other 4 cm apart (torso frame: +y is left): the
    # closest the planner's 1 cm between body parts allows hands whose normals may tilt 20 deg.
    duration_s: 1.0
    do: !Together
      parts:
        - !Reach {hand: right, landmark: sternum, offset_T_m: [0.35, -0.02, 0.0], palm_normal_T: [0, 1, 0]}
        - !Reach {hand: left, landmark: sternum, offset_T_m: [0.35, 0.02, 0.0], palm_normal_T: [0, -1, 0]}
