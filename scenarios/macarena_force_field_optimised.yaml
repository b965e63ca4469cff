# The force field with the settings `adonis-drake optimize scenarios/search_force_field.yaml
# --budget 60 --workers 2 --seed 0` found (trial 41 of 60, 343 s on this machine's 2 cores): the
# median over the subtasks of squared jerk over the via-point minimum-jerk bound 227, against the
# hand-tuned scenario's 387 (macarena_force_field.yaml, the search's first trial). Every goal is still
# reached and every pair of body parts apart (by 0.001 cm: thin). Figure 3's "ours force, optimised".
# The values are the trial's, unrounded, so this run is that trial.
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  field_gain_N_s_m: 50.88886535832333
  reach_time_s: 1.2866289289766448
  bell_floor: 0.23716698939223924
  final_gain_per_s: 13.72869655236208
  blend_s: 0.3948513385621205
  via_tolerance_m: 0.024087234660911568
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
