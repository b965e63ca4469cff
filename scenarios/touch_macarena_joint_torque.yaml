# The Macarena with touches (tasks/macarena_touch.yaml) under joint-space PD torque control:
# the standard run's settings, with self-contact simulated (Drake's point contact, SAP at 1 ms).
# The hands land on the back of the head (7-8), the ribs (9-10) and the hips (11-12), stay on the
# hips through the hip circles (13) and meet in the clap (14).
dance_path: ../tasks/macarena_touch.yaml
controller: !JointTorqueConfig
  postures_path: ""
  lead_in_s: 0.25
  settle_s: 0.5
  time_scaling: minimum_jerk
  gravity_compensation: planned_dynamics
plant:
  time_step_s: 0.001
  self_contact: true
output:
  playback: false
