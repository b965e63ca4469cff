# The Macarena under joint-space PD torque control (paper Section 6): `make run`'s first run.
# Key postures are planned by InverseKinematics from the dance (planning/ik_postures.py): palm on
# each target facing the body, 1 cm between every pair of body parts, elbows toward natural places,
# collision-free via postures. The dance is tasks/macarena_ik.yaml (targets moved where two hands
# cannot share a place; see its header). The plan is cached under .cache/ by a hash of its inputs
# (~70 s the first time). The PD is fed the plan's inverse dynamics (planned_dynamics), so the arm
# follows the collision-free spline within ~2 deg; with gravity alone it lags up to 19 deg in the
# fast crossing moves and cuts 3 cm into the other arm.
# Relative paths are resolved against this file's folder. Any field of JointTorqueConfig (e.g.
# gains: {type_kp: {...}, kd: {right_elbow_flexion: 3.0}}) can be set under the controller's tag.
# The paper's hand placements with hand-made postures: paper_macarena_joint_torque.yaml.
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
