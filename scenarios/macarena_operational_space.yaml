# The Macarena under operational-space control of the palms (Khatib 1987): the "standard Cartesian
# control" the paper measures its controllers against. The same IK plan as the other controllers
# (tasks/macarena_ik.yaml, the paper's torque-driven durations), each palm on the minimum-jerk path
# through the plan's via palms (path: cartesian), both palms' poses tracked as critically damped
# 6 Hz second-order systems, a posture servo toward the plan in the null space, the waist and neck
# on the shared servos. Any field of OperationalSpaceConfig can be set under the controller's tag.
dance_path: ../tasks/macarena_ik.yaml
controller: !OperationalSpaceConfig
  postures_path: ""
  path: cartesian
  task_frequency_hz: 6.0
  orientation_frequency_hz: 6.0
  singular_damping: 0.001
  damping_ratio: 1.0
  null_space_frequency_hz: 6.0
  control_rate_hz: 250.0
  lead_in_s: 0.25
  settle_s: 0.5
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
