"""The force field as a Drake LeafSystem: the plant's state in, the rates of the hand forces' and
the servos' commands out (their holds, in C++, are the builder's).

At the field's rate (`field_rate_hz`, a reflex loop slower than the plant's 1 kHz) an unrestricted
update reads both palms' pose and velocity and both elbows' position and velocity (Drake's
kinematics at the plant's state, on a plant context of the system's own), steps the sequencer and
computes the forces (and, in orientation mode, the palm torques: the rotational part of the same
spatial force) of the field law. Between updates every command moves linearly (a first-order
hold), so nothing the plant feels steps at the field's rate and the jerk integral measures the
motion, not the rate (a test compares per-subtask jerk with a 1 kHz field):

- the palm and elbow forces and the palm torques, expressed in the palm's and forearm's frames
  (`applicator.commands`), move from the previous update's value to the latest over one period (a
  delay of one period); Drake's `Propeller` (`applicator.hand_force_applicator`) applies them;
- the servos' set-points and gravity torques move toward their values at the end of the period:
  the set-points' smoothstep glide there, and g(q + P v), Drake's gravity torque at the posture
  one period ahead.

The system outputs each command's rate (`hand_force_rate`, `servo_setpoint_rate`,
`servo_gravity_rate`), which C++ discrete integrators (the builder's holds) turn into the
applicator's and the servos' inputs: no Python runs at the plant's step.

State: the sequencer's `SequencerState` (abstract), and as named discrete groups the logged
signals (`equilibrium_points`, `active_subtask`, `control_point`), the holds' rates, the values
the holds reach at the end of the period, and the last update's world-frame forces, all served to
other systems by Drake without calling Python.
"""

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem

from adonis_drake.controllers.force_field import applicator
from adonis_drake.controllers.force_field.readout import FieldCommand
from adonis_drake.controllers.force_field.sequencer import HandsSeen, Sequencer, SequencerState
from adonis_drake.model import HANDS, NUM_DOF, Adonis


class ForceFieldSystem(LeafSystem):
    """Convergent force fields at both palms, their EPs sequenced through control points."""

    def __init__(self, adonis: Adonis, sequencer: Sequencer, period_s: float):
        super().__init__()
        self._sequencer = sequencer
        self._period_s = period_s
        self._plant = adonis.plant
        self._palm_frames = [adonis.palm_frame(hand) for hand in HANDS]
        self._elbow_frames = applicator.elbow_frames(adonis)
        # Drake's kinematics and gravity on a context of the plant's own, set from the measured
        # state at each update (the diagram's plant context belongs to the simulator).
        self._plant_context = adonis.plant.CreateDefaultContext()

        self._plant_state = self.DeclareVectorInputPort("plant_state", adonis.plant.num_multibody_states())
        initial = sequencer.initial_state()
        self._sequencer_state = self.DeclareAbstractState(Value[object](initial))
        initial_forces_W, self._initial_commands = self._initial_forces()
        self._forces_W = self.DeclareDiscreteState(initial_forces_W)
        self._force_rate = self.DeclareDiscreteState(applicator.NUM_COMMANDS)
        self._force_end = self.DeclareDiscreteState(self._initial_commands)
        self._eps = self.DeclareDiscreteState(np.concatenate(initial.hold_W))
        self._subtask = self.DeclareDiscreteState([0.0])
        self._point = self.DeclareDiscreteState([-1.0])
        self._setpoint_rate = self.DeclareDiscreteState(2 * NUM_DOF)
        self._gravity_rate = self.DeclareDiscreteState(NUM_DOF)
        self._setpoint_end = self.DeclareDiscreteState(self.initial_servo_desired_state())
        self._gravity_end = self.DeclareDiscreteState(self.initial_servo_gravity())
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

        self.DeclareStateOutputPort("hand_force_rate", self._force_rate)
        self.DeclareStateOutputPort("equilibrium_points", self._eps)
        self.DeclareStateOutputPort("active_subtask", self._subtask)
        self.DeclareStateOutputPort("control_point", self._point)
        self.DeclareStateOutputPort("servo_setpoint_rate", self._setpoint_rate)
        self.DeclareStateOutputPort("servo_gravity_rate", self._gravity_rate)

    # ----- where the holds start -----
    def initial_hand_commands(self) -> np.ndarray:
        """The applicator's commands (18) of the initial posture: the hand-force hold's initial state."""
        return self._initial_commands.copy()

    def _initial_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """(world-frame forces (18), the applicator's commands (18)) of the plant's default state at
        t = 0, as the initialization event computes them: held until the first update (no ramp from zero)."""
        x = self._plant.GetPositionsAndVelocities(self._plant.CreateDefaultContext())
        seen, R_WE = self._seen(x)
        command = self._sequencer.forces_and_eps(self._sequencer.initial_state(), 0.0, seen)
        return self._world_forces(command), self._commands(command, seen, R_WE)

    def initial_servo_desired_state(self) -> np.ndarray:
        """[q_set; 0] before the dance (40): the set-point hold's initial state."""
        return np.concatenate([self._sequencer.initial_state().servo_from, np.zeros(NUM_DOF)])

    def initial_servo_gravity(self) -> np.ndarray:
        """g(q) at the plant's default posture (20, N m): the gravity hold's initial state."""
        context = self._plant.CreateDefaultContext()
        return -self._plant.CalcGravityGeneralizedForces(context)

    # ----- the update -----
    def _seen(self, x: np.ndarray) -> tuple[HandsSeen, np.ndarray]:
        """The palms' poses and velocities and the elbows' positions and velocities, by Drake's
        kinematics at state x; and the forearms' orientations R_WE (2, 3, 3)."""
        self._plant.SetPositionsAndVelocities(self._plant_context, x)
        c = self._plant_context
        palms = [frame.CalcPoseInWorld(c) for frame in self._palm_frames]
        palm_v = [frame.CalcSpatialVelocityInWorld(c) for frame in self._palm_frames]
        elbows = [frame.CalcPoseInWorld(c) for frame in self._elbow_frames]
        seen = HandsSeen(p_W=np.array([X.translation() for X in palms]),
                         v_W=np.array([V.translational() for V in palm_v]),
                         e_W=np.array([X.translation() for X in elbows]),
                         ve_W=np.array([f.CalcSpatialVelocityInWorld(c).translational() for f in self._elbow_frames]),
                         R_WP=np.array([X.rotation().matrix() for X in palms]),
                         w_WP=np.array([V.rotational() for V in palm_v]))
        return seen, np.array([X.rotation().matrix() for X in elbows])

    @staticmethod
    def _world_forces(command: FieldCommand) -> np.ndarray:
        """The palm forces, elbow forces and palm torques (18, world frame) of a command."""
        return np.concatenate([command.palm_forces_W.ravel(), command.elbow_forces_W.ravel(),
                               command.palm_torques_W.ravel()])

    @staticmethod
    def _commands(command: FieldCommand, seen: HandsSeen, R_WE: np.ndarray) -> np.ndarray:
        """A command in the applicator's body frames (18)."""
        return applicator.commands(command.palm_forces_W, command.palm_torques_W, command.elbow_forces_W,
                                   seen.R_WP, R_WE)

    def _gravity_ahead(self, x: np.ndarray) -> np.ndarray:
        """g(q + P v): the gravity torque (20, N m) at the posture one period ahead, by Drake."""
        q, v = x[:NUM_DOF], x[NUM_DOF:]
        self._plant.SetPositions(self._plant_context, q + self._period_s * v)
        return -self._plant.CalcGravityGeneralizedForces(self._plant_context)

    def _store(self, context, state, s: SequencerState, x: np.ndarray, seen: HandsSeen, R_WE: np.ndarray, *,
               initializing: bool = False) -> None:
        """Stores the sequencer state `s` with what it gives now to the hands as seen (plant state x):
        forces, EPs, logged signals, and the holds' rates toward their values at the period's end."""
        t = context.get_time()
        command = self._sequencer.forces_and_eps(s, t, seen)
        state.get_mutable_abstract_state(self._sequencer_state).set_value(s)
        state.get_mutable_discrete_state(self._forces_W).set_value(self._world_forces(command))
        state.get_mutable_discrete_state(self._eps).set_value(command.eps_W.ravel())
        state.get_mutable_discrete_state(self._subtask).set_value([self._sequencer.active_subtask(s)])
        state.get_mutable_discrete_state(self._point).set_value([self._sequencer.control_point(s)])
        if initializing:  # the holds rest at their initial states
            return
        setpoint_end = np.concatenate([self._sequencer.servo_setpoints(s, t + self._period_s),
                                       self._sequencer.servo_velocities(s, t + self._period_s)])
        gravity_end = self._gravity_ahead(x)
        for rate, end, value in ((self._force_rate, self._force_end, self._commands(command, seen, R_WE)),
                                 (self._setpoint_rate, self._setpoint_end, setpoint_end),
                                 (self._gravity_rate, self._gravity_end, gravity_end)):
            start = context.get_discrete_state(end).get_value()  # where the hold is now
            state.get_mutable_discrete_state(rate).set_value((value - start) / self._period_s)
            state.get_mutable_discrete_state(end).set_value(value)

    def _initialize(self, context, state):
        """The forces of the initial posture, held until the first update (no ramp from zero)."""
        s = context.get_abstract_state(self._sequencer_state).get_value()
        x = self._plant_state.Eval(context)
        self._store(context, state, s, x, *self._seen(x), initializing=True)

    def _update(self, context, state):
        """One reflex-loop tick: see the hands, step the sequencer, compute the field and the holds."""
        x = self._plant_state.Eval(context)
        seen, R_WE = self._seen(x)
        s = context.get_abstract_state(self._sequencer_state).get_value()
        self._store(context, state, self._sequencer.step(s, context.get_time(), seen), x, seen, R_WE)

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

    def _last_forces_W(self, root_context) -> np.ndarray:
        """(6, 3): right and left palm force, right and left elbow force, right and left palm torque."""
        context = self.GetMyContextFromRoot(root_context)
        return context.get_discrete_state(self._forces_W).get_value().reshape(6, 3).copy()

    def palm_forces_W(self, root_context) -> np.ndarray:
        """(2, 3) the palm forces the last update computed (world frame, N)."""
        return self._last_forces_W(root_context)[:2]

    def elbow_forces_W(self, root_context) -> np.ndarray:
        """(2, 3) the elbow forces the last update computed (world frame, N; zero without elbow fields)."""
        return self._last_forces_W(root_context)[2:4]

    def palm_torques_W(self, root_context) -> np.ndarray:
        """(2, 3) the palm torques the last update computed (world frame, N m; zero in paper mode)."""
        return self._last_forces_W(root_context)[4:]
