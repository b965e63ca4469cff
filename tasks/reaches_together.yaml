# A dance written outside the Macarena: both hands to their own ribs together, the left arm up
# above the head, its wrist waving (10 deg about where the reach leaves it: 15 would pass its -30 deg
# limit) while the right hand holds the ribs, and a clap; the eyes follow the left hand up and its
# wave, then the clap. Pulled straight from the hanging arm to the ribs, the force field's left hand
# went 2 cm into the thigh; its control points now follow the plan's path where the path curves
# around the body (tests/test_arm_above_head.py).
name: reaches_together
source: "co-active reaches, an overhead reach and a wave while the other hand holds a goal, gaze, a clap"
steps:
  - {id: 1, description: "Both hands to their own ribs together", duration_s: 1.2,
     do: !Together {parts: [!Reach {hand: right, landmark: right_ribs, offset_T_m: [0.04, -0.03, 0.0]},
                            !Reach {hand: left, landmark: left_ribs, offset_T_m: [0.04, 0.03, 0.0]}]}}
  - {id: 2, description: "Left arm up above the head, palm forward, eyes on it", duration_s: 1.5,
     do: !Together {parts: [!Reach {hand: left, landmark: left_shoulder_top, offset_T_m: [0.03, 0.0, 0.50],
                                    palm_normal_T: [1, 0, 0]},
                            !LookAt {at: left_palm}]}}
  - {id: 3, description: "Wave the left wrist above the head", duration_s: 3.0,
     do: !Together {parts: [!Oscillate {amplitudes_deg: {left_wrist_deviation: 10}, frequency_hz: 1.0, cycles: 3},
                            !LookAt {at: left_palm}]}}
  - {id: 4, description: "Clap, both hands meeting in front of the chest", duration_s: 1.2,
     do: !Together {parts: [!Reach {hand: right, landmark: sternum, offset_T_m: [0.35, -0.02, 0.0],
                                    palm_normal_T: [0, 1, 0]},
                            !Reach {hand: left, landmark: sternum, offset_T_m: [0.35, 0.02, 0.0],
                                    palm_normal_T: [0, -1, 0]},
                            !LookAt {at: right_palm}]}}
