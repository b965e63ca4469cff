"""Operational-space control of the palms (Khatib 1987): the "standard Cartesian control" the
paper measures its two controllers against, from the plant's state to the torques.

1. **The plan.** The same IK plan as the other controllers (`controllers.plan`), timed at a
   minimum-jerk pace; with `path: cartesian` (the default) each subtask re-planned so that the
   moving palm runs the minimum-jerk path through the plan's via palms (`planning.cartesian_paths`).
   `desired_motion` plays it as [q_d; v_d; a_d]; the palms' desired poses, velocities and
   accelerations are Drake's kinematics at that state (x_d, J v_d, J a_d + Jdot v_d).
2. **The task.** Both palms' poses (orientation and position, 12 rows), tracked throughout: the
   palm's orientation is the plan's, the one the dance names where it names one. Each error decays
   as a critically damped second-order system: a_x = a_d + Kd e' + Kp e, Kp = omega^2, Kd = 2 omega.
3. **The law** (`system.py`, every 4 ms at the default `control_rate_hz`, on the state a period
   ahead, its torques moving linearly to the next value: `controllers.reflex`). On the 14 arm
   joints, with M, J and Jdot v from Drake (`CalcMassMatrix`, `CalcJacobianSpatialVelocity`,
   `CalcBiasSpatialAcceleration`):

       tau = J^T Lambda (a_x - J_T a_T - Jdot v) + N^T tau_posture + C v - g + D v + M_AT a_T,
       Lambda = (J M^-1 J^T + eps I)^-1,  N^T = I - J^T (M^-1 J^T Lambda)^T,

   (a_T the trunk's planned acceleration, D the joints' damping), so that J vdot + Jdot v = a_x:
   the palms move as designed, decoupled (eps, damped least squares, bounds Lambda where a
   straight arm loses rank; the task is taken in J's singular directions, those with a singular
   value below `singular_value_floor` faded out of it; a joint near a limit is pushed off it),
   and tau_posture =
   M (Kp e + Kd e'), a pull toward the plan's posture at one natural frequency in every joint
   direction, acts in the task's null space (the elbows' swivel stays the plan's). The waist and
   neck (no task) are held by the shared servos (`controllers.servos`), the law feeding them their
   gravity torque; effort limits are the servos' saturation.

`builder.py` wires it: plant state and `desired_motion` -> `operational_space` ->
`feedforward_torque` -> `trunk_servo` -> actuation -> plant. `config.py` holds every setting.
"""

from adonis_drake.controllers.operational_space.builder import add_operational_space_controller, reads_ik_plan, validate
from adonis_drake.controllers.operational_space.config import OperationalSpaceConfig

__all__ = ["OperationalSpaceConfig", "add_operational_space_controller", "reads_ik_plan", "validate"]
