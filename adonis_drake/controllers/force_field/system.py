"""The force field as a Drake LeafSystem: the plant's state in, forces at the palms and the
servos' commands out.

At the field's rate (`field_rate_hz`, a reflex loop slower than the plant's 1 kHz) an unrestricted
update reads both palms' pose and velocity and both elbows' position and velocity (Drake's
kinematics at the plant's state, on a plant context of the system's own), steps the sequencer and
computes the forces (and, in orientation mode, the palm torques: the rotational part of the same
spatial force) of the field law. Between
updates every command moves linearly (a first-order hold), so nothing the plant feels steps at the
field's rate and the jerk integral measures the motion, not the rate (a test compares per-subtask
jerk with a 1 kHz field):

- the palm and elbow forces and the palm torques move from the previous update's value to the
  latest over one period (a delay of one period), computed by the `spatial_forces` output at every
  plant step;
- the servos' set-points and gravity torques move toward their values at the end of the period:
  the set-points' smoothstep glide there, and g(q + P v), Drake's gravity torque at the posture
  one period ahead. The system outputs their rates (`servo_setpoint_rate`, `servo_gravity_rate`),
  which two C++ discrete integrators (the builder's holds) turn into the servos' inputs.

State: the sequencer's `SequencerState` and the `ForceHold` (abstract), and as named discrete
groups the logged signals (`equilibrium_points`, `active_subtask`, `control_point`), the holds'
rates and the values the holds reach at the end of the period, all served to other systems by
Drake without calling Python.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.common.cpp_param import List
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import LeafSystem

from adonis_drake.controllers.force_field.sequencer import HandsSeen, Sequencer, SequencerState
from adonis_drake.model import HANDS, NUM_DOF, Adonis


@dataclass(frozen=True, eq=False)
class ForceHold:
    """The palm and elbow forces and the palm torques (6, 3: right and left palm force, right and
    left elbow force, N; right and left palm torque, N m; world frame) of the last two updates and
    when the last one ran."""

    before_W: np.ndarray
    now_W: np.ndarray
    updated_s: float

    def __deepcopy__(self, memo):
        """Shared, not copied: it is immutable (Drake copies abstract state on every update)."""
        return self


class ForceFieldSystem(LeafSystem):
    """Convergent force fields at both palms, their EPs sequenced through control points."""

    def __init__(self, adonis: Adonis, sequencer: Sequencer, period_s: float):
        super().__init__()
        self._sequencer = sequencer
        self._period_s = period_s
        self._plant = adonis.plant
        self._palm_frames = [adonis.palm_frame(hand) for hand in HANDS]
        # The elbow fields act at the elbow joint: the forearm's body origin.
        self._elbow_frames = [adonis.plant.GetBodyByName(f"{hand}_forearm").body_frame() for hand in HANDS]
        # Drake's kinematics and gravity on a context of the plant's own, set from the measured
        # state at each update (the diagram's plant context belongs to the simulator).
        self._plant_context = adonis.plant.CreateDefaultContext()
        # The force objects are built once; each step only their forces are replaced.
        self._forces = []
        for frame in [*self._palm_frames, *self._elbow_frames]:
            force = ExternallyAppliedSpatialForce_[float]()
            force.body_index = frame.body().index()
            force.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
            force.F_Bq_W = SpatialForce(np.zeros(3), np.zeros(3))
            self._forces.append(force)
        self._zero3 = np.zeros(3)

        self._plant_state = self.DeclareVectorInputPort("plant_state", adonis.plant.num_multibody_states())
        initial = sequencer.initial_state()
        self._sequencer_state = self.DeclareAbstractState(Value[object](initial))
        zero = np.zeros((6, 3))
        self._force_hold = self.DeclareAbstractState(Value[object](ForceHold(zero, zero, 0.0)))
        self._eps = self.DeclareDiscreteState(np.concatenate(initial.hold_W))
        self._subtask = self.DeclareDiscreteState([0.0])
        self._point = self.DeclareDiscreteState([-1.0])
        self._setpoint_rate = self.DeclareDiscreteState(2 * NUM_DOF)
        self._gravity_rate = self.DeclareDiscreteState(NUM_DOF)
        self._setpoint_end = self.DeclareDiscreteState(self.initial_servo_desired_state())
        self._gravity_end = self.DeclareDiscreteState(self.initial_servo_gravity())
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: Value[List[ExternallyAppliedSpatialForce_[float]]](), self._calc_spatial_forces,
            prerequisites_of_calc={self.time_ticket(), self.abstract_state_ticket(self._force_hold)})
        self.DeclareStateOutputPort("equilibrium_points", self._eps)
        self.DeclareStateOutputPort("active_subtask", self._subtask)
        self.DeclareStateOutputPort("control_point", self._point)
        self.DeclareStateOutputPort("servo_setpoint_rate", self._setpoint_rate)
        self.DeclareStateOutputPort("servo_gravity_rate", self._gravity_rate)

    # ----- where the servos' holds start -----
    def initial_servo_desired_state(self) -> np.ndarray:
        """[q_set; 0] before the dance (40): the set-point hold's initial state."""
        return np.concatenate([self._sequencer.initial_state().servo_from, np.zeros(NUM_DOF)])

    def initial_servo_gravity(self) -> np.ndarray:
        """g(q) at the plant's default posture (20, N m): the gravity hold's initial state."""
        context = self._plant.CreateDefaultContext()
        return -self._plant.CalcGravityGeneralizedForces(context)

    # ----- the update -----
    def _seen(self, x: np.ndarray) -> HandsSeen:
        """The palms' poses and velocities and the elbows' positions and velocities, by Drake's
        kinematics at state x."""
        self._plant.SetPositionsAndVelocities(self._plant_context, x)
        c = self._plant_context
        palms = [frame.CalcPoseInWorld(c) for frame in self._palm_frames]
        palm_v = [frame.CalcSpatialVelocityInWorld(c) for frame in self._palm_frames]
        return HandsSeen(p_W=np.array([X.translation() for X in palms]),
                         v_W=np.array([V.translational() for V in palm_v]),
                         e_W=np.array([f.CalcPoseInWorld(c).translation() for f in self._elbow_frames]),
                         ve_W=np.array([f.CalcSpatialVelocityInWorld(c).translational() for f in self._elbow_frames]),
                         R_WP=np.array([X.rotation().matrix() for X in palms]),
                         w_WP=np.array([V.rotational() for V in palm_v]))

    def _gravity_ahead(self, x: np.ndarray) -> np.ndarray:
        """g(q + P v): the gravity torque (20, N m) at the posture one period ahead, by Drake."""
        q, v = x[:NUM_DOF], x[NUM_DOF:]
        self._plant.SetPositions(self._plant_context, q + self._period_s * v)
        return -self._plant.CalcGravityGeneralizedForces(self._plant_context)

    def _store(self, context, state, s: SequencerState, x: np.ndarray, seen: HandsSeen,
               forces_before_W: np.ndarray | None) -> None:
        """Stores the sequencer state `s` with what it gives now to the hands as seen (plant state x):
        forces, EPs, logged signals, and the holds' rates toward their values at the period's end."""
        t = context.get_time()
        command = self._sequencer.forces_and_eps(s, t, seen)
        forces = np.vstack([command.palm_forces_W, command.elbow_forces_W, command.palm_torques_W])
        eps = command.eps_W
        state.get_mutable_abstract_state(self._sequencer_state).set_value(s)
        state.get_mutable_abstract_state(self._force_hold).set_value(
            ForceHold(forces if forces_before_W is None else forces_before_W, forces, t))
        state.get_mutable_discrete_state(self._eps).set_value(eps.ravel())
        state.get_mutable_discrete_state(self._subtask).set_value([self._sequencer.active_subtask(s)])
        state.get_mutable_discrete_state(self._point).set_value([self._sequencer.control_point(s)])
        if forces_before_W is None:  # initialization: the holds rest at their initial states
            return
        setpoint_end = np.concatenate([self._sequencer.servo_setpoints(s, t + self._period_s),
                                       self._sequencer.servo_velocities(s, t + self._period_s)])
        gravity_end = self._gravity_ahead(x)
        for rate, end, value in ((self._setpoint_rate, self._setpoint_end, setpoint_end),
                                 (self._gravity_rate, self._gravity_end, gravity_end)):
            start = context.get_discrete_state(end).get_value()  # where the hold is now
            state.get_mutable_discrete_state(rate).set_value((value - start) / self._period_s)
            state.get_mutable_discrete_state(end).set_value(value)

    def _initialize(self, context, state):
        """The forces of the initial posture, held until the first update (no ramp from zero)."""
        s = context.get_abstract_state(self._sequencer_state).get_value()
        x = self._plant_state.Eval(context)
        self._store(context, state, s, x, self._seen(x), None)

    def _update(self, context, state):
        """One reflex-loop tick: see the hands, step the sequencer, compute the field and the holds."""
        x = self._plant_state.Eval(context)
        seen = self._seen(x)
        s = context.get_abstract_state(self._sequencer_state).get_value()
        stepped = self._sequencer.step(s, context.get_time(), seen)
        forces_before_W = context.get_abstract_state(self._force_hold).get_value().now_W
        self._store(context, state, stepped, x, seen, forces_before_W)

    # ----- the per-step output -----
    def _calc_spatial_forces(self, context, output):
        """The force list for the plant: the first-order hold between the last two updates."""
        hold = context.get_abstract_state(self._force_hold).get_value()
        u = min(1.0, (context.get_time() - hold.updated_s) / self._period_s)
        held_W = hold.before_W + u * (hold.now_W - hold.before_W)
        torques_W = (held_W[4], held_W[5], self._zero3, self._zero3)  # the palms turn; the elbows are pulled
        for force, f_W, tau_W in zip(self._forces, held_W[:4], torques_W, strict=True):
            force.F_Bq_W = SpatialForce(tau_W, f_W)
        output.set_value(self._forces)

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

    def palm_forces_W(self, root_context) -> np.ndarray:
        """(2, 3) the palm forces the last update computed (world frame, N)."""
        return self.GetMyContextFromRoot(root_context).get_abstract_state(self._force_hold).get_value().now_W[:2].copy()

    def elbow_forces_W(self, root_context) -> np.ndarray:
        """(2, 3) the elbow forces the last update computed (world frame, N; zero without elbow fields)."""
        hold = self.GetMyContextFromRoot(root_context).get_abstract_state(self._force_hold).get_value()
        return hold.now_W[2:4].copy()

    def palm_torques_W(self, root_context) -> np.ndarray:
        """(2, 3) the palm torques the last update computed (world frame, N m; zero in paper mode)."""
        return self.GetMyContextFromRoot(root_context).get_abstract_state(self._force_hold).get_value().now_W[4:].copy()
