# The Macarena with the head's gaze (the paper, Section 8: "head gaze can add much in terms of
# naturalness of motion and its implementation is straightforward"): the standard dance
# (tasks/macarena_ik.yaml, the same times and targets, but the left hand's on the hip in 12-13) with
# the eyes on the moving hand wherever the head can follow it. Each step is a !Together of the step's own primitive and a !LookAt. The
# planner turns the neck alone toward the palm where the step's posture puts it, as far as its
# limits allow (on the ribs and hips, 9-12, the chin is down as far as it goes). In 6-8 the head
# faces ahead, a point 1 m in front at eye height, turned before the arm reaches: the hand that
# crosses to the right shoulder and the hands behind the head pass close by it, and turned toward
# them the head left the arms no room (the planner refused 7 and 8, naming the pair). The hip
# circles (13) keep the gaze of the step before; the clap (14) looks at the meeting palms.
name: macarena_gaze
source: "tasks/macarena_ik.yaml, with a !LookAt in every step but 13"
steps:
  - id: 1
    description: Extend right arm straight out, palm down
    duration_s: 0.70
    do: !Together
      parts:
        - !Posture
          hand: right
          joints_deg: {right_shoulder_flexion: 90, right_shoulder_abduction: 0, right_shoulder_rotation: 15,
                       right_elbow_flexion: 0, right_wrist_pronation: 75, right_wrist_flexion: 0,
                       right_wrist_deviation: 0}
          palm_normal: down
        - !LookAt {at: right_palm}
  - id: 2
    description: Extend left arm straight out, palm down
    duration_s: 0.57
    do: !Together
      parts:
        - !Posture
          hand: left
          joints_deg: {left_shoulder_flexion: 90, left_shoulder_abduction: 0, left_shoulder_rotation: 15,
                       left_elbow_flexion: 0, left_wrist_pronation: 75, left_wrist_flexion: 0,
                       left_wrist_deviation: 0}
          palm_normal: down
        - !LookAt {at: left_palm}
  - id: 3
    description: Rotate right hand, palm up
    duration_s: 0.73
    do: !Together
      parts:
        - !Posture
          hand: right
          joints_deg: {right_shoulder_flexion: 90, right_shoulder_abduction: 0, right_shoulder_rotation: -15,
                       right_elbow_flexion: 0, right_wrist_pronation: -75, right_wrist_flexion: 0,
                       right_wrist_deviation: 0}
          palm_normal: up
        - !LookAt {at: right_palm}
  - id: 4
    description: Rotate left hand, palm up
    duration_s: 0.53
    do: !Together
      parts:
        - !Posture
          hand: left
          joints_deg: {left_shoulder_flexion: 90, left_shoulder_abduction: 0, left_shoulder_rotation: -15,
                       left_elbow_flexion: 0, left_wrist_pronation: -75, left_wrist_flexion: 0,
                       left_wrist_deviation: 0}
          palm_normal: up
        - !LookAt {at: left_palm}
  - id: 5
    description: Touch right hand to top of left shoulder
    duration_s: 0.57
    do: !Together
      parts:
        - !Reach {hand: right, landmark: left_shoulder_top, offset_T_m: [0.12, -0.05, 0.02]}
        - !LookAt {at: right_palm}
  - id: 6
    description: Touch left hand to top of right shoulder
    duration_s: 0.90
    do: !Together
      parts:
        - !Reach {hand: left, landmark: right_shoulder_top, offset_T_m: [0.12, 0.05, 0.02]}
        - !LookAt {at: sternum, offset_T_m: [1.0, 0.0, 0.23]}
  - id: 7
    description: Touch right hand to the back of the head
    duration_s: 0.90
    do: !Together
      parts:
        - !Reach {hand: right, landmark: head_back, offset_T_m: [-0.01, -0.03, 0.05]}
        - !LookAt {at: sternum, offset_T_m: [1.0, 0.0, 0.23]}
  - id: 8
    description: Touch left hand to the back of the head
    duration_s: 0.70
    do: !Together
      parts:
        - !Reach {hand: left, landmark: head_back, offset_T_m: [-0.01, 0.03, -0.05]}
        - !LookAt {at: sternum, offset_T_m: [1.0, 0.0, 0.23]}
  - id: 9
    description: Touch right hand to the left side of the ribs
    duration_s: 0.60
    do: !Together
      parts:
        - !Reach {hand: right, landmark: left_ribs, offset_T_m: [0.04, 0.0, -0.06]}
        - !LookAt {at: right_palm}
  - id: 10
    description: Touch left hand to the right side of the ribs
    duration_s: 0.67
    do: !Together
      parts:
        - !Reach {hand: left, landmark: right_ribs, offset_T_m: [0.04, 0.0, 0.06]}
        - !LookAt {at: left_palm}
  - id: 11
    description: Move right hand to the right hip
    duration_s: 0.60
    do: !Together
      parts:
        - !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.02, 0.0]}
        - !LookAt {at: right_palm}
  - id: 12
    description: Move left hand to the left hip
    duration_s: 1.00
    # The left hand 3 cm off the hip, not the standard dance's 2: from the posture this dance's
    # earlier steps leave the left arm in (its wrist turned 40 deg the other way), the hip circles of
    # 13 brought the hand within 1 cm of the thigh at 19% of a circle and no IK sample kept it clear.
    do: !Together
      parts:
        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.03, 0.0]}
        - !LookAt {at: left_palm}
  - id: 13
    description: Hip circles, hands kept on the hips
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
        - !Reach {hand: left, landmark: left_hip, offset_T_m: [0.0, 0.03, 0.0]}  # as in 12
  - id: 14
    description: Clap, both hands meeting in front of the chest
    duration_s: 1.0
    do: !Together
      parts:
        - !Reach {hand: right, landmark: sternum, offset_T_m: [0.35, -0.02, 0.0], palm_normal_T: [0, 1, 0]}
        - !Reach {hand: left, landmark: sternum, offset_T_m: [0.35, 0.02, 0.0], palm_normal_T: [0, -1, 0]}
        - !LookAt {at: right_palm}
