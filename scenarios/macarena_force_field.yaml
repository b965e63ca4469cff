# The Macarena under convergent force fields at the hands (paper Section 5): `make run`'s second run,
# on the same dance as the joint-torque run (tasks/macarena_ik.yaml) with the hand-placed control
# points (their goals follow the dance). Control points derived from the joint-torque controller's
# IK plan (control_points_path: "") are an option; neither keeps every pair of body parts clear yet
# (README, "A believable body").
# The paper's hand placements: paper_macarena_force_field.yaml.
# Relative paths are resolved against this file's folder. Any field of ForceFieldConfig (e.g.
# servo_gains, combination: winner_take_all) can be set under the controller's tag.
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ../tasks/macarena_force_field.yaml
  field_gain_N_s_m: 40.0
  reach_time_s: 1.0
  bell_floor: 0.18
  final_gain_per_s: 12.0
  blend_s: 0.25
  servo_glide_s: 1.0
  combination: vector_sum
  reach_tolerance_m: 0.02
  reach_speed_m_s: 0.05
  via_tolerance_m: 0.06
  timeout_s: 4.0
  lead_in_s: 0.25
  settle_s: 0.5
  field_rate_hz: 200.0
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
