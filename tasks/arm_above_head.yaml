# An arm raised straight above the head, palm forward, held there.
name: arm_above_head
source: "the planner plans for the body only: a reach above the head, an everyday dance move"
steps:
  - {id: 1, description: "Raise the right arm straight above the head, palm forward", duration_s: 1.5,
     do: !Reach {hand: right, landmark: right_shoulder_top, offset_T_m: [0.03, 0.0, 0.50], palm_normal_T: [1, 0, 0]}}
