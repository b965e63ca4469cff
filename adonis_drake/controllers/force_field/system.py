"""The force field as a Drake system: the plant's state in; the hands' spatial forces, the servos'
desired state and the logged readings out (the package docstring walks through it)."""

import numpy as np
from pydrake.common.cpp_param import List
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import Value
from pydrake.math import RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_

from adonis_drake.controllers.force_field.sequencer import FieldCommand, HandsSeen, Sequencer, SequencerState
from adonis_drake.controllers.reflex import ReflexRateSystem
from adonis_drake.model import HANDS, NUM_DOF, Adonis

# The bodies' points the fields pull, in the order of the `spatial_forces` signal: one spatial force
# [torque (N m); force (N)] each, world frame (the elbows' torques are zero).
BODIES_PULLED = ("right palm", "left palm", "right elbow", "left elbow")


class ForceFieldSystem(ReflexRateSystem):
    """Convergent force fields at both palms (and elbows), their EPs sequenced through control
    points, thinking at the field's rate (`controllers.reflex`)."""

    def __init__(self, adonis: Adonis, sequencer: Sequencer, period_s: float):
        super().__init__(period_s)
        self._sequencer = sequencer
        plant = self._plant = adonis.plant
        self._palm_frames = [adonis.palm_frame(hand) for hand in HANDS]
        # The elbow fields act at the forearms' origins, the elbow joints.
        self._elbow_frames = [plant.GetBodyByName(f"{hand}_forearm").body_frame() for hand in HANDS]
        # Drake's kinematics on a plant context of the system's own, set from the measured state
        # (the diagram's plant context belongs to the simulator).
        self._plant_context = plant.CreateDefaultContext()
        self._plant_state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._sequencer_state = self.DeclareAbstractState(Value[object](sequencer.initial_state()))
        # The palms' and elbows' velocities seen at the last thought, for the forward model (m/s).
        self._last_velocities = self.DeclareDiscreteState(12)

        self.declare_signal("spatial_forces", 6 * len(BODIES_PULLED))
        self.declare_signal("servo_command", 3 * NUM_DOF)
        for name, size in (("equilibrium_points", 6), ("active_subtask", 1), ("control_point", 1)):
            self.declare_signal(name, size, "held")
        # One applied force per body the fields pull (its point fixed in the body); their values
        # are set at each evaluation of `spatial_forces`.
        self._applied = []
        for frame in self._palm_frames + self._elbow_frames:
            applied = ExternallyAppliedSpatialForce_[float]()
            applied.body_index = frame.body().index()
            applied.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
            self._applied.append(applied)
        self.DeclareAbstractOutputPort("spatial_forces", lambda: Value[List[ExternallyAppliedSpatialForce_[float]]](),
                                       self._calc_spatial_forces,
                                       prerequisites_of_calc={self.time_ticket(), self.xd_ticket()})
        for name in ("servo_command", "equilibrium_points", "active_subtask", "control_point"):
            self.declare_signal_output_port(name)

    # ----- what the field sees -----
    def _seen(self, x: np.ndarray) -> HandsSeen:
        """The palms' poses and velocities and the elbows' positions and velocities at state x, by
        Drake's kinematics (one pose and one spatial velocity per frame, from the plant's cache)."""
        c = self._plant_context
        self._plant.SetPositionsAndVelocities(c, x)
        X_WP = [frame.CalcPoseInWorld(c) for frame in self._palm_frames]
        V_WP = [frame.CalcSpatialVelocityInWorld(c) for frame in self._palm_frames]
        return HandsSeen(p_W=np.array([X.translation() for X in X_WP]),
                         v_W=np.array([V.translational() for V in V_WP]),
                         e_W=np.array([frame.CalcPoseInWorld(c).translation() for frame in self._elbow_frames]),
                         ve_W=np.array([frame.CalcSpatialVelocityInWorld(c).translational()
                                        for frame in self._elbow_frames]),
                         R_WP=np.array([X.rotation().matrix() for X in X_WP]),
                         w_WP=np.array([V.rotational() for V in V_WP]))

    # ----- the thought -----
    def think(self, context, state, *, initializing: bool) -> dict[str, np.ndarray]:
        """See the hands, step the sequencer (not at initialization: the dance starts after its
        lead-in), and give what the fields and the servos should reach one period from now: the
        forces for the hands as the forward model expects them then, at that time (the field's
        delay compensated), the servos' set-points and gravity torque for that time too."""
        t = context.get_time()
        h = 0.0 if initializing else self.period_s  # how far ahead the thought is felt in full
        x = self._plant_state.Eval(context)
        seen = self._seen(x)
        velocities = np.concatenate([seen.v_W, seen.ve_W]).ravel()
        last = velocities if initializing else context.get_discrete_state(self._last_velocities).get_value()
        state.get_mutable_discrete_state(self._last_velocities).set_value(velocities)
        s = context.get_abstract_state(self._sequencer_state).get_value()
        if not initializing:
            s = self._sequencer.step(s, t, seen)
            state.get_mutable_abstract_state(self._sequencer_state).set_value(s)
        accelerations = (velocities - last).reshape(4, 3) / self.period_s
        command: FieldCommand = self._sequencer.forces_and_eps(s, t + h, forward_model(seen, accelerations, h))
        zero = np.zeros((2, 3))
        return {
            "spatial_forces": np.hstack([np.vstack([command.palm_torques_W, zero]),
                                         np.vstack([command.palm_forces_W, command.elbow_forces_W])]).ravel(),
            # [q_d; v_d; g]: the set-points, their rates and the torque that holds the body against gravity.
            "servo_command": np.concatenate([self._sequencer.servo_setpoints(s, t + h),
                                             self._sequencer.servo_velocities(s, t + h),
                                             self._gravity_torque(x, h)]),
            "equilibrium_points": command.eps_W.ravel(),
            "active_subtask": [self._sequencer.active_subtask(s)],
            "control_point": [self._sequencer.control_point(s)],
        }

    def _gravity_torque(self, x: np.ndarray, h: float) -> np.ndarray:
        """-tau_g (20, N m) of the posture h seconds ahead of state x, q + h v, by Drake: what the
        servos' gravity term should be when the linear signal reaches it."""
        self._plant.SetPositions(self._plant_context, x[:NUM_DOF] + h * x[NUM_DOF:])
        return -self._plant.CalcGravityGeneralizedForces(self._plant_context)

    def _calc_spatial_forces(self, context, output) -> None:
        """The served `spatial_forces` signal as the plant's applied spatial forces (BODIES_PULLED)."""
        F = self.served(context, "spatial_forces")
        for i, applied in enumerate(self._applied):
            applied.F_Bq_W = SpatialForce(F[6 * i:6 * i + 6])
        output.set_value(self._applied)

    # ----- for the run loop and the tests -----
    def sequencer_state(self, root_context) -> SequencerState:
        """The sequencer's state in a diagram context."""
        return self.GetMyContextFromRoot(root_context).get_abstract_state(self._sequencer_state).get_value()

    def stop_time(self, root_context) -> float | None:
        """When the simulation should end (last subtask done + settle), or None while dancing."""
        return self._sequencer.stop_time(self.sequencer_state(root_context))

    def active_point(self, root_context) -> tuple[int, int, float]:
        """(active subtask id or 0, control point index or -1, when that point was switched on, s)."""
        s = self.sequencer_state(root_context)
        return self._sequencer.active_subtask(s), self._sequencer.control_point(s), s.switched_s

    def last_forces_W(self, root_context) -> np.ndarray:
        """(4, 6) the spatial forces [torque; force] the last thought computed, on BODIES_PULLED
        (world frame, N m and N)."""
        return self.latest(self.GetMyContextFromRoot(root_context), "spatial_forces").reshape(4, 6)


def forward_model(seen: HandsSeen, accelerations: np.ndarray, h: float) -> HandsSeen:
    """The hands as expected h seconds after they were `seen`: palms and elbows at constant
    accelerations (4, 3; palms then elbows, m/s^2, from the last two looks), the palms turning at
    constant angular velocity. A field that thinks every period and is felt in full a period later
    would otherwise act on hands one period old, a delay in its velocity feedback (motor control's
    forward model, e.g. Wolpert & Miall 1996). No angular acceleration: the palm's rotational
    basis (c_r / inertia ~130 /s) is faster than the field thinks, and one estimated from two looks
    is stale (docs/performance.md)."""
    a, ae = accelerations[:2], accelerations[2:]
    return HandsSeen(p_W=seen.p_W + h * seen.v_W + 0.5 * h * h * a, v_W=seen.v_W + h * a,
                     e_W=seen.e_W + h * seen.ve_W + 0.5 * h * h * ae, ve_W=seen.ve_W + h * ae,
                     R_WP=np.array([_turned(R, w, h) for R, w in zip(seen.R_WP, seen.w_WP, strict=True)]),
                     w_WP=seen.w_WP)


def _turned(R_WP: np.ndarray, w_W: np.ndarray, h: float) -> np.ndarray:
    """R_WP turned for h seconds at the constant angular velocity w_W (world frame)."""
    speed = float(np.linalg.norm(w_W))
    if speed * h < 1e-12:
        return R_WP
    return RotationMatrix(AngleAxis(speed * h, w_W / speed)).matrix() @ R_WP
