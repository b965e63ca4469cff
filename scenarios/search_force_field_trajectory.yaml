# The force field's second search (`adonis-drake optimize scenarios/search_force_field_trajectory.yaml
# --budget 30 --workers 2 --seed 0 --out runs/search_force_field_trajectory`): EPs on the plan's
# path in time (ep_motion: trajectory), the moving palm at the minimum-jerk pace (ep_pace: palm),
# instead of through its points; the field's stiffness and the
# dance's pace to tune (timing.scale at most 3.5: the ten subtasks within 1.2x the paper's 21.3 s).
# Its best is committed as scenarios/macarena_force_field_optimised.yaml.
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  ep_motion: trajectory
  ep_pace: palm
  field_gain_N_s_m: 80.0
  final_gain_per_s: 24.0
timing:
  scale: 3.0
search:
  parameters:
    - {name: controller.field_gain_N_s_m, low: 40.0, high: 160.0}
    - {name: controller.final_gain_per_s, low: 10.0, high: 40.0}
    - {name: timing.scale, low: 2.0, high: 3.5}
  sampler: cmaes
