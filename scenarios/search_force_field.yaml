# The force field's jerk-minimising search (`adonis-drake optimize scenarios/search_force_field.yaml
# --budget 60 --workers 2 --out runs/search_force_field`): the standard scenario's settings, and the
# field's pace and shape to tune. Its best is committed as scenarios/macarena_force_field_optimised.yaml.
dance_path: ../tasks/macarena_ik.yaml
controller: !ForceFieldConfig
  control_points_path: ""
  via_tolerance_m: 0.015
limits:
  max_simulated_s: 600
search:
  parameters:
    - {name: controller.field_gain_N_s_m, low: 20.0, high: 80.0}
    - {name: controller.reach_time_s, low: 0.3, high: 2.0}
    - {name: controller.bell_floor, low: 0.05, high: 0.5}
    - {name: controller.final_gain_per_s, low: 6.0, high: 24.0}
    - {name: controller.blend_s, low: 0.05, high: 0.6}
    - {name: controller.via_tolerance_m, low: 0.01, high: 0.05}
  sampler: cmaes
