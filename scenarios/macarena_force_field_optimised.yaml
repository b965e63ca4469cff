# The force field with the settings the searches found. The first, over the paper-style field
# (scenarios/search_force_field.yaml: EPs through the plan's points; 60 trials) got the median
# squared jerk over the via-point bound from the hand-tuned 387 to 227. This is the best of the
# second (`adonis-drake optimize scenarios/search_force_field_trajectory.yaml --budget 30
# --workers 2 --seed 0`, 90 s): the EPs move along the plan's path in time (ep_motion:
# trajectory), the moving palm at the minimum-jerk pace (ep_pace: palm), median ratio 3.75 (3.90 at
# its start), one bell of palm speed per reach, every goal reached, clearance >= 0.5 cm. The ten
# subtasks 1-2, 5-12 take 25.1 s (1.18x the paper's force-driven 21.3 s). Figure 3's "ours force,
# optimised". The values are the trial's, unrounded. The search ran the field at 200 Hz without its
# forward model; at today's 100 Hz with it the median ratio is 4.70 (make run).
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  ep_motion: trajectory
  ep_pace: palm
  field_gain_N_s_m: 71.9543616751673
  final_gain_per_s: 10.74592218570276
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
timing:
  scale: 3.4831091067714697
