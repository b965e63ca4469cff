# Control points of the force-field controller (paper Section 5), per subtask of tasks/macarena.yaml.
# Each point is the EP of one basis field on the moving hand; the EP moves on to the next point when
# the hand gets there. "goal" is the subtask's goal: the landmark plus its offset (Cartesian
# subtasks) or, for the joint-space subtasks 1-2, the palm of the goal posture by forward
# kinematics. "torso" points are given in the torso frame (m: x forward, y left, z up from the
# waist joint); they are the intermediate points that keep the hand and forearm off the head and
# torso, taken from the joint-torque plan's via waypoints (experiments/design_key_postures.py) and
# mirrored (y -> -y) for the left hand.
source: "goals from tasks/macarena.yaml; vias from the joint-torque via waypoints, by hand"
not_applicable: [3, 4]
not_applicable_reason: >-
  Turning the palm up is a joint-space orientation goal: a field on the palm's position cannot
  express it (the paper marks these subtasks '*' for the force-driven controller).
subtasks:
  - subtask: 1
    points: [{kind: goal}]
  - subtask: 2
    points: [{kind: goal}]
  - subtask: 5
    points:
      - {kind: torso, p_T_m: [0.25, 0.10, 0.45], note: "in front of the chest, over the left arm's root"}
      - {kind: goal}
  - subtask: 6
    points:
      - {kind: torso, p_T_m: [0.25, -0.10, 0.45], note: "mirror of subtask 5's via"}
      - {kind: goal}
  - subtask: 7
    points:
      - {kind: torso, p_T_m: [0.30, 0.0, 0.50], note: "in front of the chin, so the forearm clears the face"}
      - {kind: torso, p_T_m: [0.25, -0.12, 0.68], note: "raised in front of the face"}
      - {kind: torso, p_T_m: [0.02, -0.16, 0.76], note: "over the right of the head"}
      - {kind: torso, p_T_m: [-0.16, -0.10, 0.62], note: "behind and above the back of the head"}
      - {kind: goal}
  - subtask: 8
    points:
      - {kind: torso, p_T_m: [0.30, 0.0, 0.50], note: "mirror of subtask 7's vias"}
      - {kind: torso, p_T_m: [0.25, 0.12, 0.68], note: "mirror"}
      - {kind: torso, p_T_m: [0.02, 0.16, 0.76], note: "mirror"}
      - {kind: torso, p_T_m: [-0.16, 0.10, 0.62], note: "mirror"}
      - {kind: goal}
  - subtask: 9
    points:
      - {kind: torso, p_T_m: [-0.05, -0.32, 0.60], note: "out to the right of the head"}
      - {kind: torso, p_T_m: [0.32, -0.08, 0.28], note: "in front of the chest"}
      - {kind: goal}
  - subtask: 10
    points:
      - {kind: torso, p_T_m: [-0.05, 0.32, 0.60], note: "mirror of subtask 9's vias"}
      - {kind: torso, p_T_m: [0.32, 0.08, 0.28], note: "mirror"}
      - {kind: goal}
  - subtask: 11
    points:
      - {kind: torso, p_T_m: [0.30, 0.08, 0.16], note: "drawn forward off the ribs"}
      - {kind: torso, p_T_m: [0.25, -0.24, -0.04], note: "in front of the right hip, below the ribs"}
      - {kind: goal}
  - subtask: 12
    points:
      - {kind: torso, p_T_m: [0.30, -0.08, 0.16], note: "mirror of subtask 11's vias"}
      - {kind: torso, p_T_m: [0.25, 0.24, -0.04], note: "mirror"}
      - {kind: goal}
