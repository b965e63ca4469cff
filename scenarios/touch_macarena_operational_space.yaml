# The Macarena with touches (tasks/macarena_touch.yaml) under operational-space control of the
# palms, with self-contact simulated (Drake's point contact, SAP at 1 ms). The hands land on the
# back of the head (7-8), the ribs (9-10) and the hips (11-12), stay on the hips through the hip
# circles (13) and meet in the clap (14).
#
# Two settings differ from the standard run (macarena_operational_space.yaml):
# - path: joint. Touches are planned along joint-space paths (the way onto a surface is the plan's
#   straight-in approach), so the palms follow the IK plan's palms, not separate palm paths.
# - control_rate_hz: 500. At the standard 250 Hz the law diverges in 11, where the plan's way from
#   the ribs to the hip sweeps the arm out to the side at about 5 m/s through shoulder abduction
#   90 deg (the shoulder's flexion and rotation axes in line); at 500 Hz it is stable there, as
#   robots run operational-space control (500-1000 Hz). docs/touch.md says more.
dance_path: ../tasks/macarena_touch.yaml
controller: !OperationalSpaceConfig
  postures_path: ""
  path: joint
  task_frequency_hz: 6.0
  orientation_frequency_hz: 6.0
  singular_damping: 0.001
  damping_ratio: 1.0
  null_space_frequency_hz: 6.0
  control_rate_hz: 500.0
  lead_in_s: 0.25
  settle_s: 0.5
plant:
  time_step_s: 0.001
  self_contact: true
output:
  playback: false
