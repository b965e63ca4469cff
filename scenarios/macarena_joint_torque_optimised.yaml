# The joint-torque controller with the subtask durations `adonis-drake optimize
# scenarios/search_joint_torque.yaml --budget 40 --workers 2 --seed 0` found (trial 9 of 40, 63 s):
# the median over the subtasks of squared jerk over the via-point bound 4.43, against the hand-tuned
# 4.45 (macarena_joint_torque.yaml, the search's first trial) - no real gain: the ratio does not
# depend on a subtask's duration for a perfectly tracked path (jerk and bound both scale as T^-5),
# so durations move it only through the PD's tracking; the plan's path and via timing set it
# (README, "Jerk-minimising search"). Figure 3's "ours torque, optimised".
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
  durations_s: {"3": 0.7638656941436928, "4": 0.5244418327374659, "6": 0.92046482987058,
                "8": 0.937739021578045, "9": 0.9458810933582502}
