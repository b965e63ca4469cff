# The force field with the settings the searches found. The first, over the paper-style field
# (scenarios/search_force_field.yaml: EPs through the plan's points; 60 trials) got the median
# squared jerk over the via-point bound from the hand-tuned 387 to 227. The second, which this is
# (`adonis-drake optimize scenarios/search_force_field_trajectory.yaml --budget 30 --workers 2
# --seed 0`, trial 27 of 30, 90 s), moves the EPs along the plan's path in time (ep_motion:
# trajectory) and got it to 3.13 (3.19 at its start), every goal reached, clearance >= 0.5 cm,
# the ten subtasks 1-2, 5-12 in 22.9 s. Figure 3's "ours force, optimised". The values are the
# trial's, unrounded, so this run is that trial.
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  ep_motion: trajectory
  field_gain_N_s_m: 108.223970568848
  final_gain_per_s: 12.792989891317717
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
timing:
  scale: 3.17454841363847
