# The Macarena under joint-space PD torque control with key postures planned by InverseKinematics
# from the dance (planning/ik_postures.py): palm on each target facing the body, 1 cm between every
# pair of body parts, elbows toward natural places, collision-free via postures. The dance is
# tasks/macarena_ik.yaml (targets moved where two hands cannot share a place; see its header).
# The plan is cached under .cache/ by a hash of its inputs (~70 s the first time).
dance_path: ../tasks/macarena_ik.yaml
controller: !JointTorqueConfig
  postures_path: ""
  lead_in_s: 0.25
  settle_s: 0.5
  gravity_compensation: planned
plant:
  time_step_s: 0.001
  self_contact: false
output:
  playback: false
