# The Macarena under convergent force fields at the hands (paper Section 5): `make run`'s second run,
# on the same dance and the same IK plan as the joint-torque run (tasks/macarena_ik.yaml): its
# control points are the palm of every via and key posture of the plan, each with the posture's
# elbow position as the EP of a second field at the elbow and its humeral-rotation and wrist
# angles as servo set-points (planning/field_control_points.py). Intermediate points are
# passed within 1.5 cm (the hand-placed points' 6 cm cut the plan's corners into the other arm and
# the hips). The hand-placed control points: control_points_path: ../tasks/macarena_force_field.yaml
# with via_tolerance_m: 0.06; the paper's hand placements: paper_macarena_force_field.yaml.
# Relative paths are resolved against this file's folder. Any field of ForceFieldConfig (e.g.
# servo_gains, combination: winner_take_all) can be set under the controller's tag.
dance_path: ../tasks/macarena_ik.yaml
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
  self_contact: false
output:
  playback: false
limits:
  # Every derived point timing out would take 332 s (the run takes ~70 s): the bound the up-front
  # limit checks.
  max_simulated_s: 400.0
