"""The operational-space law as a Drake system at its reflex rate: the plant's state and the plan's
motion in, the joint torques out (the package docstring walks through it)."""

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from adonis_drake.controllers.operational_space.config import ARM_TYPES, OperationalSpaceConfig
from adonis_drake.controllers.reflex import ReflexRateSystem
from adonis_drake.controllers.servos import PdGains, joint_type
from adonis_drake.model import HANDS, JOINT_NAMES, NUM_DOF, Adonis

ARM = np.array([i for i, n in enumerate(JOINT_NAMES) if joint_type(n) in ARM_TYPES])  # the 14 arm joints


def smoothstep(x: np.ndarray) -> np.ndarray:
    """0 at x <= 0, 1 at x >= 1, 3x^2 - 2x^3 between (C1: a weight that fades without a jolt)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


class OperationalSpaceSystem(ReflexRateSystem):
    """Both palms' poses follow the plan's by tau = J^T Lambda (a_d + Kd e' + Kp e - Jdot v)
    + N^T tau_posture + C v - g + D v + M_AT a_T on the arms (and a push off any joint limit within
    `limit_zone_deg`), the trunk's gravity handed to its servos; computed every period at the state
    a period ahead (`controllers.reflex`)."""

    def __init__(self, adonis: Adonis, config: OperationalSpaceConfig, period_s: float):
        super().__init__(period_s)
        self._plant = plant = adonis.plant
        self._palms = [adonis.palm_frame(hand) for hand in HANDS]
        self._world = plant.world_frame()
        # Drake's kinematics and dynamics on contexts of the system's own: the measured state, and
        # the plan's (whose palms are the task's desired poses).
        self._measured = plant.CreateDefaultContext()
        self._planned = plant.CreateDefaultContext()
        self._plant_state = self.DeclareVectorInputPort("plant_state", 2 * NUM_DOF)
        self._desired_motion = self.DeclareVectorInputPort("desired_motion", 3 * NUM_DOF)  # [q_d; v_d; a_d]
        self.declare_signal("feedforward_torque", NUM_DOF)
        self.declare_signal_output_port("feedforward_torque")
        kp, kd = config.task_gains(config.task_frequency_hz)
        kp_r, kd_r = config.task_gains(config.orientation_frequency_hz)
        # Per palm, rows [turn (3); move (3)] as Drake's spatial vectors order them.
        self._kp = np.tile(np.r_[kp_r, kp_r, kp_r, kp, kp, kp], len(HANDS))
        self._kd = np.tile(np.r_[kd_r, kd_r, kd_r, kd, kd, kd], len(HANDS))
        null_kp, _ = PdGains().vectors()
        # The posture servo pulls every joint direction back at one natural frequency (its torque is
        # M times an acceleration): by joint gains, a direction of little inertia (the shoulder's
        # three axes near gimbal lock, raised past 90 deg) was too stiff for the law's rate.
        self._null_kp, self._null_kd = config.task_gains(config.null_space_frequency_hz)
        self._singular_damping = config.singular_damping
        self._singular_value_floor = config.singular_value_floor
        # The arms' joint damping in the plant (the URDF's; their servos add none), N m s/rad: the
        # law pays it like the Coriolis terms.
        self._damping = np.array([plant.GetJointByName(JOINT_NAMES[i]).default_damping_vector()[0] for i in ARM])
        self._trunk = np.array([i for i in range(NUM_DOF) if i not in ARM])
        self._arm_arm, self._arm_trunk = np.ix_(ARM, ARM), np.ix_(ARM, self._trunk)  # blocks of M
        self._task_eye = np.eye(6 * len(HANDS))
        # Joint limits: within `limit_zone_deg` of one, a joint is pushed back by the joint-torque
        # controller's stiffness (the palms' task alone would take a straight elbow past 0 into its
        # -5 deg stop: along a straight arm the palm reaches a little farther).
        self._lower = plant.GetPositionLowerLimits()[ARM]
        self._upper = plant.GetPositionUpperLimits()[ARM]
        self._zone = np.radians(config.limit_zone_deg)
        self._limit_kp = null_kp[ARM]

    def think(self, context, state, *, initializing: bool) -> dict[str, np.ndarray]:
        """The torques for one period ahead: the measured and the planned state carried forward by
        h (their velocities; the plan's acceleration too), the law evaluated there."""
        h = 0.0 if initializing else self.period_s
        x = self._plant_state.Eval(context)
        q, v = x[:NUM_DOF], x[NUM_DOF:]
        d = self._desired_motion.Eval(context)
        q_d, v_d, a_d = d[:NUM_DOF], d[NUM_DOF:2 * NUM_DOF], d[2 * NUM_DOF:]
        return {"feedforward_torque": self.torque(q + h * v, v, q_d + h * v_d + 0.5 * h * h * a_d, v_d + h * a_d,
                                                  a_d)}

    def torque(self, q, v, q_d, v_d, a_d) -> np.ndarray:
        """(20,) N m: the law on the arms at state (q, v) for the plan's (q_d, v_d, a_d); minus the
        gravity torque on the waist and neck, the feedforward of their servos."""
        plant = self._plant
        plant.SetPositionsAndVelocities(self._measured, np.concatenate([q, v]))
        # The palms' desired poses are the plan's arms on the trunk where it is: the task is the
        # palms' place on the body (a trunk swayed by its servos does not pull a held arm straight
        # past its stop toward a palm target fixed in the world).
        q_d, v_d = q_d.copy(), v_d.copy()
        q_d[self._trunk], v_d[self._trunk] = q[self._trunk], v[self._trunk]
        plant.SetPositionsAndVelocities(self._planned, np.concatenate([q_d, v_d]))
        J, error, error_rate, a_task, bias = [], [], [], [], []
        for frame in self._palms:
            J_WP = self._jacobian(self._measured, frame)
            J_d = self._jacobian(self._planned, frame)
            X_WP, X_d = frame.CalcPoseInWorld(self._measured), frame.CalcPoseInWorld(self._planned)
            turn = (X_d.rotation() @ X_WP.rotation().inverse()).ToAngleAxis()  # R_WPd R_WP^T
            error.append(np.concatenate([turn.angle() * turn.axis(), X_d.translation() - X_WP.translation()]))
            error_rate.append(J_d @ v_d - J_WP @ v)
            a_task.append(J_d @ a_d + self._bias(self._planned, frame))
            bias.append(self._bias(self._measured, frame))
            J.append(J_WP)
        J = np.vstack(J)
        # The trunk's servos move it as planned: its acceleration's share of the palms' is the plan's
        # (and the arms pay its inertial torque, M_AT a_T, below).
        a_x = (np.concatenate(a_task) + self._kd * np.concatenate(error_rate) + self._kp * np.concatenate(error)
               - J[:, self._trunk] @ a_d[self._trunk])
        # The task in J's singular directions, each weighted by how far it is from singular
        # (`singular_value_floor`); all weights 1, this is the palms' task as it is.
        U, sigma, _ = np.linalg.svd(J[:, ARM], full_matrices=False)
        floor = self._singular_value_floor
        T = (U * (smoothstep(sigma / floor) if floor > 0 else 1.0)).T
        J_A = T @ J[:, ARM]
        M = plant.CalcMassMatrix(self._measured)
        M_A = M[self._arm_arm]
        M_inv = np.linalg.inv(M_A)
        Lambda = np.linalg.inv(J_A @ M_inv @ J_A.T + self._singular_damping * self._task_eye)
        J_bar = M_inv @ J_A.T @ Lambda  # the dynamically consistent inverse
        posture = M_A @ (self._null_kp * (q_d - q)[ARM] + self._null_kd * (v_d - v)[ARM])
        gravity = plant.CalcGravityGeneralizedForces(self._measured)
        tau = -gravity
        tau[ARM] = (J_A.T @ (Lambda @ (T @ (a_x - np.concatenate(bias))))
                    + posture - J_A.T @ (J_bar.T @ posture)
                    + (plant.CalcBiasTerm(self._measured) - gravity)[ARM] + self._damping * v[ARM]
                    + M[self._arm_trunk] @ a_d[self._trunk]
                    + self._limit_kp * (np.maximum(0.0, self._zone - (q[ARM] - self._lower))
                                        - np.maximum(0.0, self._zone - (self._upper - q[ARM]))))
        return tau

    def _jacobian(self, context, frame) -> np.ndarray:
        """(6, 20) the palm's spatial-velocity Jacobian in the world frame, [turn; move] rows."""
        return self._plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame, np.zeros(3),
                                                       self._world, self._world)

    def _bias(self, context, frame) -> np.ndarray:
        """(6,) Jdot v of the palm at the context's state, world frame."""
        return self._plant.CalcBiasSpatialAcceleration(context, JacobianWrtVariable.kV, frame, np.zeros(3),
                                                       self._world, self._world).get_coeffs()
