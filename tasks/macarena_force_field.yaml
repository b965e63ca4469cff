# Control points of the force-field controller (paper Section 5), per subtask of tasks/macarena.yaml.
# Each point is the EP of one basis field on the moving hand; the EP moves on to the next point when
# the hand gets there. "goal" is the subtask's goal: the landmark plus its offset (Cartesian
# subtasks) or, for the joint-space subtasks 1-2, the palm of the goal posture by forward
# kinematics. "torso" points are given in the torso frame (m: x forward, y left, z up from the
# waist joint); they are the intermediate points that keep the hand and forearm off the head and
# torso, taken from the joint-torque plan's via waypoints (experiments/design_key_postures.py) and
# mirrored (y -> -y) for the left hand. arm_servo_deg on a point: the moving arm's humeral
# rotation set-point from that point on (servoed like the wrists; see force_field.py).
source: "goals from tasks/macarena.yaml; vias from the joint-torque via waypoints, by hand"
not_applicable: [3, 4]
not_applicable_reason: >-
  Turning the palm up is a joint-space orientation goal: a field on the palm's position cannot
  express it (the paper marks these subtasks '*' for the force-driven controller).
subtasks:
  - subtask: 1
    points: [{kind: goal, arm_servo_deg: {shoulder_rotation: 15}}]
  - subtask: 2
    points: [{kind: goal, arm_servo_deg: {shoulder_rotation: 15}}]
  - subtask: 5
    points:
      - {kind: torso, p_T_m: [0.35, -0.05, 0.55], arm_servo_deg: {shoulder_rotation: 75},
         note: "raised in front, so the elbow comes up"}
      - {kind: torso, p_T_m: [0.20, 0.12, 0.50], note: "over the left arm's root, in front of the shoulder"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 74.3, wrist_pronation: -56.2, wrist_flexion: 31.2, wrist_deviation: 11.1}}
  - subtask: 6
    points:
      - {kind: torso, p_T_m: [0.35, 0.05, 0.55], arm_servo_deg: {shoulder_rotation: 75},
         note: "mirror of subtask 5"}
      - {kind: torso, p_T_m: [0.20, -0.12, 0.50], note: "mirror of subtask 5"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 74.3, wrist_pronation: -56.2, wrist_flexion: 31.2, wrist_deviation: 11.1}}
  - subtask: 7
    points:
      - {kind: torso, p_T_m: [0.32, 0.08, 0.35], note: "forward and down off the shoulder, clear of the chin"}
      - {kind: torso, p_T_m: [0.32, 0.0, 0.52], arm_servo_deg: {shoulder_rotation: 45},
         note: "in front of the chin"}
      - {kind: torso, p_T_m: [0.25, -0.12, 0.68], note: "raised in front of the face"}
      - {kind: torso, p_T_m: [0.02, -0.16, 0.76], note: "over the right of the head"}
      - {kind: torso, p_T_m: [-0.14, -0.14, 0.56], arm_servo_deg: {shoulder_rotation: 65, wrist_flexion: -40},
         note: "behind and above the back of the head"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 49.2, wrist_pronation: -44.6, wrist_flexion: 35.0, wrist_deviation: -13.8}}
  - subtask: 8
    points:
      - {kind: torso, p_T_m: [0.32, -0.08, 0.35], note: "mirror of subtask 7"}
      - {kind: torso, p_T_m: [0.32, 0, 0.52], arm_servo_deg: {shoulder_rotation: 45},
         note: "mirror of subtask 7"}
      - {kind: torso, p_T_m: [0.25, 0.12, 0.68], note: "mirror of subtask 7"}
      - {kind: torso, p_T_m: [0.02, 0.16, 0.76], note: "mirror of subtask 7"}
      - {kind: torso, p_T_m: [-0.14, 0.14, 0.56], arm_servo_deg: {shoulder_rotation: 65, wrist_flexion: -40},
         note: "mirror of subtask 7"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 49.2, wrist_pronation: -44.6, wrist_flexion: 35.0, wrist_deviation: -13.8}}
  - subtask: 9
    points:
      - {kind: torso, p_T_m: [-0.05, -0.32, 0.60], note: "out to the right of the head"}
      - {kind: torso, p_T_m: [0.45, -0.12, 0.35], arm_servo_deg: {shoulder_rotation: 77},
         note: "reached forward, so the elbow comes in front of the body"}
      - {kind: torso, p_T_m: [0.32, 0.05, 0.20], note: "in front of the left ribs"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 77.1, wrist_pronation: 10.8, wrist_flexion: 21.7, wrist_deviation: -10.2}}
  - subtask: 10
    points:
      - {kind: torso, p_T_m: [-0.05, 0.32, 0.60], note: "mirror of subtask 9"}
      - {kind: torso, p_T_m: [0.45, 0.12, 0.35], arm_servo_deg: {shoulder_rotation: 77},
         note: "mirror of subtask 9"}
      - {kind: torso, p_T_m: [0.32, -0.05, 0.20], note: "mirror of subtask 9"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 77.1, wrist_pronation: 10.8, wrist_flexion: 21.7, wrist_deviation: -10.2}}
  - subtask: 11
    points:
      - {kind: torso, p_T_m: [0.40, -0.05, 0.15], note: "drawn forward off the ribs"}
      - {kind: torso, p_T_m: [0.28, -0.26, -0.04], note: "in front of the right hip, below the ribs"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 15.3, wrist_pronation: 7.3, wrist_flexion: 19.2, wrist_deviation: -9.1}}
  - subtask: 12
    points:
      - {kind: torso, p_T_m: [0.40, 0.05, 0.15], note: "mirror of subtask 11"}
      - {kind: torso, p_T_m: [0.28, 0.26, -0.04], note: "mirror of subtask 11"}
      - {kind: goal, arm_servo_deg: {shoulder_rotation: 15.3, wrist_pronation: 7.3, wrist_flexion: 19.2, wrist_deviation: -9.1}}
