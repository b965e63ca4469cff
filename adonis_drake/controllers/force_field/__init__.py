"""The convergent force-field controller (paper Section 5), from the plant's state to the forces.

1. **The plan**, made before the run (`planning.field_plan`, from `planning.field_control_points`):
   each subtask's control points are the equilibrium points (EPs) its moving palm is pulled
   through, fixed in the world; the last is the dance's goal. By default they are the palms (and
   elbows) of the same key and via postures the joint-torque controller tracks; a control-point
   file may give them instead. An oscillating subtask has a rhythm (`planning.field_rhythm`): its
   EPs follow the plan's path in time. This folder holds what runs with the simulation.
2. **Seeing** (`system.py`, `ForceFieldSystem.think`, every 10 ms at the default `field_rate_hz`,
   like a spinal reflex loop). The plant's state [q; v] comes in on `plant_state`; Drake's
   kinematics on the system's own plant context gives both palms' poses and spatial velocities and
   both elbows' positions and velocities (`HandsSeen`). What the thought gives is felt in full one
   period later, so the law acts on the hands as a forward model expects them then
   (`forward_model`: constant accelerations from the last two looks).
3. **Sequencing** (`sequencer.py`, `Sequencer.step`, a pure function of state, time and what is
   seen). The EP of a moving palm switches to the next control point when the palm is within
   `via_tolerance_m` of the current one (at the last point: within `reach_tolerance_m`, or for a
   touch within its press of the pressed palm, and slower than `reach_speed_m_s`; in orientation
   mode the palm turned and the elbow placed as well; a touch is then held `touch_hold_s` before the
   next subtask); a point that takes longer than `timeout_s` abandons its subtask. For `blend_s`
   after a switch the old and the new basis act together with smoothly shifting weights. A hand not
   dancing is held where it was last put. Both hands of a two-hand subtask switch in lock-step.
4. **The law** (`law.py`, pure functions). Each basis pulls its palm toward its EP along a
   minimum-jerk speed bell, F = c (v_des - v); the moving elbow is pulled to its EP by the same law,
   and in orientation mode a rotational basis turns each palm with a torque c_r (w_des - w).
5. **Serving** (`controllers.reflex`). The thought's forces and torques, one spatial force per
   pulled body (`BODIES_PULLED`), move linearly to their new values over the next period, so the
   plant never feels a step at the field's rate. `spatial_forces` goes straight into the plant's
   applied-force input; `servo_command` ([q_d; v_d; g]: the waist, neck, humeral-rotation and, in
   paper mode, wrist set-points, gliding by smoothstep to each point's values, and Drake's gravity
   torque of the posture a period ahead) goes to the shared PD servos (`controllers.servos`),
   Drake's C++ systems. The logged `equilibrium_points`, `active_subtask` and `control_point` are
   held between thoughts.

`builder.py` wires it: plant state -> `force_field` -> spatial forces -> plant, and
`force_field` -> `servo` -> actuation -> plant. `config.py` holds every setting, validated.
"""

from adonis_drake.controllers.force_field.builder import add_force_field_controller, reads_ik_plan, validate
from adonis_drake.controllers.force_field.config import ForceFieldConfig

__all__ = ["ForceFieldConfig", "add_force_field_controller", "reads_ik_plan", "validate"]
