# The Macarena under joint-space PD torque control (paper Section 6),
# on the paper's hand placements (tasks/macarena.yaml: both hands on one point of the shoulder, the
# head and the ribs) with the hand-made plan. Kept to compare with the paper's setting; its arms
# pass through each other (README, "A believable body").
# Relative paths are resolved against this file's folder. Any field of JointTorqueConfig (e.g.
# gains: {type_kp: {...}, kd: {right_elbow_flexion: 3.0}}) can be set under the controller's tag.
dance_path: ../tasks/macarena.yaml
controller: !JointTorqueConfig
  postures_path: ../tasks/macarena_joint_torque.yaml
  lead_in_s: 0.25
  settle_s: 0.5
  gravity_compensation: planned
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
