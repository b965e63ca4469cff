# The Macarena under convergent force fields at the hands (paper Section 5),
# on the paper's hand placements (tasks/macarena.yaml: both hands on one point of the shoulder, the
# head and the ribs) with the hand-made plan. Kept to compare with the paper's setting; its arms
# pass through each other (README, "A believable body").
# Relative paths are resolved against this file's folder. Any field of ForceFieldConfig (e.g.
# servo_gains, combination: winner_take_all) can be set under the controller's tag.
dance_path: ../tasks/macarena.yaml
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
  field_rate_hz: 100.0
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
