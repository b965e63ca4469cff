# The joint-torque controller's jerk-minimising search (`adonis-drake optimize
# scenarios/search_joint_torque.yaml --budget 30 --workers 2 --seed 0 --out runs/search_joint_torque`):
# the standard scenario with the palm on its minimum-jerk path (path: cartesian,
# planning/cartesian_paths.py), and the durations of the subtasks farthest from their via-point bound
# to tune (the reaches from rest 1-2, the palm rotations 3-4, the chest touch 5). With a perfectly
# tracked path the ratio does not depend on a duration (jerk and bound both scale as T^-5); the
# durations move it through the PD's tracking. Its best is committed as
# scenarios/macarena_joint_torque_optimised.yaml.
dance_path: ../tasks/macarena_ik.yaml
controller: !JointTorqueConfig
  postures_path: ""
  lead_in_s: 0.25
  settle_s: 0.5
  time_scaling: minimum_jerk
  gravity_compensation: planned_dynamics
  path: cartesian
search:
  parameters:
    - {name: timing.durations_s.1, low: 0.4, high: 1.5}
    - {name: timing.durations_s.2, low: 0.4, high: 1.5}
    - {name: timing.durations_s.3, low: 0.4, high: 2.0}
    - {name: timing.durations_s.4, low: 0.4, high: 2.0}
    - {name: timing.durations_s.5, low: 0.4, high: 1.5}
  sampler: cmaes
