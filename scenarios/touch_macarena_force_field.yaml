# The Macarena with touches (tasks/macarena_touch.yaml) under convergent force fields: the
# standard run's settings, with self-contact simulated (Drake's point contact, SAP at 1 ms).
# The fields' last EP of a touch is the planned palm, the hand 5 mm into what it touches: the field
# presses it there.
dance_path: ../tasks/macarena_touch.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  field_gain_N_s_m: 40.0
  reach_time_s: 1.0
  bell_floor: 0.18
  final_gain_per_s: 12.0
  blend_s: 0.25
  servo_glide_s: 1.0
  combination: vector_sum
  reach_tolerance_m: 0.02
  reach_speed_m_s: 0.05
  via_tolerance_m: 0.015
  timeout_s: 4.0
  lead_in_s: 0.25
  settle_s: 0.5
  field_rate_hz: 100.0
plant:
  time_step_s: 0.001
  self_contact: true
output:
  playback: false
limits:
  # Every derived point timing out would take 332 s (the run takes ~70 s): the bound the up-front
  # limit checks.
  max_simulated_s: 400.0
