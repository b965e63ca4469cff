# The force-field standard run on human timing: each subtask of 1-12 takes the paper's human time
# (Figure 3) as the reach time its bases share (reach_times: dance: each basis duration / points).
# Figure 3's "ours force, human timing" column.
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  field_gain_N_s_m: 40.0
  reach_time_s: 1.0
  reach_times: dance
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
  self_contact: false
output:
  playback: false
timing:
  source: human
limits:
  max_simulated_s: 400.0  # every derived point timing out: ~330 s (see macarena_force_field.yaml)
