# The joint-torque standard run on human timing: each subtask of 1-12 takes the paper's human time
# (Figure 3, data/figure3_jerk.csv) instead of the torque-driven one; the plan is the same (its vias
# are fractions of each subtask). Figure 3's "ours torque, human timing" column.
dance_path: ../tasks/macarena_ik.yaml
controller: !JointTorqueConfig
  postures_path: ""
  lead_in_s: 0.25
  settle_s: 0.5
  time_scaling: minimum_jerk
  gravity_compensation: planned_dynamics
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
timing:
  source: human
