# The operational-space controller's jerk-minimising search (`adonis-drake optimize
# scenarios/search_operational_space.yaml --budget 30 --workers 2 --seed 0 --out runs/search_operational_space`):
# the standard scenario, with the task's stiffness (its natural frequency), the posture servo's frequency
# and the durations of the reaches from rest to tune. A perfectly tracked minimum-jerk path sits at
# its via-point bound; the gains move the jerk through the tracking.
dance_path: ../tasks/macarena_ik.yaml
controller: !OperationalSpaceConfig
  postures_path: ""
  path: cartesian
  control_rate_hz: 250.0
search:
  parameters:
    - {name: controller.task_frequency_hz, low: 3.0, high: 8.0}
    - {name: controller.null_space_frequency_hz, low: 3.0, high: 10.0}
    - {name: timing.durations_s.1, low: 0.4, high: 1.5}
    - {name: timing.durations_s.2, low: 0.4, high: 1.5}
  sampler: cmaes
