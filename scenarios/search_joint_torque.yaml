# The joint-torque controller's jerk-minimising search (`adonis-drake optimize
# scenarios/search_joint_torque.yaml --budget 40 --workers 2 --out runs/search_joint_torque`): the
# standard scenario, with the durations of the subtasks farthest from their via-point bound to tune
# (the palm rotations 3-4 and the crossings 6, 8, 9). Its best is committed as
# scenarios/macarena_joint_torque_optimised.yaml.
dance_path: ../tasks/macarena_ik.yaml
controller: !JointTorqueConfig
  postures_path: ""
  lead_in_s: 0.25
  settle_s: 0.5
  time_scaling: minimum_jerk
  gravity_compensation: planned_dynamics
search:
  parameters:
    - {name: timing.durations_s.3, low: 0.4, high: 2.0}
    - {name: timing.durations_s.4, low: 0.4, high: 2.0}
    - {name: timing.durations_s.6, low: 0.6, high: 2.5}
    - {name: timing.durations_s.8, low: 0.5, high: 2.0}
    - {name: timing.durations_s.9, low: 0.5, high: 2.0}
  sampler: cmaes
