# Both hands to the opposite shoulders at once (the Macarena's 5 and 6 as one step): each is
# reachable alone, and together they are reached as the two steps one after the other would be
# (planning/ik_postures.py, `_one_hand_then_the_other`); tests/test_arm_above_head.py runs it.
name: shoulders_together
source: "co-active reaches that cross: the Macarena's 5 and 6 together"
steps:
  - {id: 1, description: "Both hands to the opposite shoulders together", duration_s: 1.5,
     do: !Together {parts: [!Reach {hand: right, landmark: left_shoulder_top, offset_T_m: [0.12, -0.05, 0.02]},
                            !Reach {hand: left, landmark: right_shoulder_top, offset_T_m: [0.12, 0.05, 0.02]}]}}
