# The force field in orientation mode (the orientation issue): `make run`'s third run, on the same
# dance and IK plan as the other two. Besides the palm's and the elbow's linear fields, a rotational
# basis field at each palm turns it to the plan's orientation at every control point (the dance's
# "palm down" / "palm up" at the end of 1-4), and holds the resting palm where it was turned. The
# forearm's rotation (wrist_pronation) is released from its servo (kp 0, its damping kept); the
# wrist's flexion and deviation and the humeral rotation stay servoed to the plan (README, "Palm
# orientation in the force field"). All twelve subtasks are danced; a subtask's last point is
# reached with the whole posture (palm position and orientation, elbow).
# The derived points split every turn of more than 60 deg at the plan's own intermediate posture,
# so the dance has ~80 control points; the up-front bound (every point timing out) is ~340 s, so
# the run limit is raised (the dance takes ~70 s).
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  orientation_fields: true
  field_gain_N_s_m: 40.0
  reach_time_s: 1.0
  bell_floor: 0.18
  final_gain_per_s: 12.0
  turn_gain_N_m_s_rad: 0.2
  turn_reach_time_s: 1.3
  turn_bell_floor: 0.18
  turn_final_gain_per_s: 12.0
  turn_tolerance_deg: 5.0
  via_turn_tolerance_deg: 20.0
  released_wrist_damping: 1.0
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
limits:
  # Every derived point timing out would take 404 s (the run takes ~80 s): the bound the up-front
  # limit checks.
  max_simulated_s: 450.0
