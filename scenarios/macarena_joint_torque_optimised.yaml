# The joint-torque controller with the palm on its minimum-jerk path and the subtask durations that
# `adonis-drake optimize scenarios/search_joint_torque.yaml --budget 30 --workers 2 --seed 0` found
# (30 trials, 86 s). The median over subtasks 1-12 of squared jerk over the via-point bound is 1.008,
# against the hand-tuned 4.45 (macarena_joint_torque.yaml).
# - The gain comes from the path, not the search. `path: cartesian` (planning/cartesian_paths.py)
#   keeps the key postures and the via palms and moves the palm on Flash & Hogan's minimum-jerk
#   path through them: 1.012 at the standard durations, the search's first trial.
# - The durations move the ratio only through the PD's tracking. For a perfectly tracked path,
#   jerk and bound both scale as T^-5.
# Figure 3's "ours torque, optimised". The plan is ~2.5 min the first time, then cached.
dance_path: ../tasks/macarena_ik.yaml
controller: !JointTorqueConfig
  postures_path: ""
  lead_in_s: 0.25
  settle_s: 0.5
  time_scaling: minimum_jerk
  gravity_compensation: planned_dynamics
  path: cartesian
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
timing:
  durations_s: {"1": 0.6217281629567297, "2": 0.6659158789530699, "3": 0.9907744543825757,
                "4": 0.5660702985440091, "5": 0.6759687289107117}
