"""The force field as a Drake LeafSystem: palms in from the plant, forces at the palms out.

At the field's rate (`field_rate_hz`, a reflex loop slower than the plant's 1 kHz) an unrestricted
update reads both palms' position and velocity (Drake's kinematics at the plant's state), steps the sequencer and
computes the forces of the field law. Between updates the force is a first-order hold: it moves
linearly from the previous update's value to the latest over one period (a delay of one period),
so the hand's acceleration has no steps at the field's rate and the jerk integral measures the
motion, not the rate (a test compares per-subtask jerk with a 1 kHz field). The servos'
set-points follow their smoothstep glide at every plant step.

State: the sequencer's `SequencerState` and the held `ForceCommand` (abstract), and the logged
signals as named discrete groups (`equilibrium_points`, `active_subtask`, `control_point`),
which Drake serves as output ports without calling Python.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.common.cpp_param import List
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import LeafSystem

from adonis_drake.controllers.force_field.sequencer import Sequencer, SequencerState
from adonis_drake.model import HANDS, NUM_DOF, Adonis


@dataclass(frozen=True, eq=False)
class ForceCommand:
    """What the per-step outputs need from the last update: the palm forces (2, 3; N, world frame)
    of the last two updates and when the last one ran, and the servos' glide."""

    before_W: np.ndarray
    now_W: np.ndarray
    updated_s: float
    servo_from: np.ndarray  # (20,) set-points at the glide's start, rad
    servo_turn: np.ndarray  # (20,) how far they turn over the glide, rad
    switched_s: float  # when the glide started, s

    def __deepcopy__(self, memo):
        """Shared, not copied: the command is immutable (Drake copies abstract state on every update)."""
        return self


class ForceFieldSystem(LeafSystem):
    """Convergent force fields at both palms, their EPs sequenced through control points."""

    def __init__(self, adonis: Adonis, sequencer: Sequencer, period_s: float):
        super().__init__()
        self._sequencer = sequencer
        self._period_s = period_s
        frames = [adonis.palm_frame(hand) for hand in HANDS]
        self._plant = adonis.plant
        self._palm_frames = frames
        # Drake's kinematics on a context of the plant's own, set from the measured state at each
        # update (the diagram's plant context belongs to the simulator).
        self._plant_context = adonis.plant.CreateDefaultContext()
        # The force objects are built once; each step only their forces are replaced.
        self._forces = []
        for frame in frames:
            force = ExternallyAppliedSpatialForce_[float]()
            force.body_index = frame.body().index()
            force.p_BoBq_B = frame.GetFixedPoseInBodyFrame().translation()
            force.F_Bq_W = SpatialForce(np.zeros(3), np.zeros(3))
            self._forces.append(force)

        self._plant_state = self.DeclareVectorInputPort("plant_state", adonis.plant.num_multibody_states())

        initial = sequencer.initial_state()
        self._sequencer_state = self.DeclareAbstractState(Value[object](initial))
        zero = np.zeros((2, 3))
        self._command = self.DeclareAbstractState(Value[object](ForceCommand(
            zero, zero, 0.0, initial.servo_from, np.zeros(NUM_DOF), 0.0)))
        self._zero3 = np.zeros(3)
        self._servo_desired_state = np.zeros(2 * NUM_DOF)  # [q_set; v_set = 0], only q_set is written
        self._eps = self.DeclareDiscreteState(np.concatenate(initial.hold_W))
        self._subtask = self.DeclareDiscreteState([0.0])
        self._point = self.DeclareDiscreteState([-1.0])
        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: Value[List[ExternallyAppliedSpatialForce_[float]]](), self._calc_spatial_forces,
            prerequisites_of_calc={self.time_ticket(), self.abstract_state_ticket(self._command)})
        self.DeclareVectorOutputPort(
            "servo_desired_state", 2 * NUM_DOF, self._calc_servo_desired_state,
            prerequisites_of_calc={self.time_ticket(), self.abstract_state_ticket(self._command)})
        self.DeclareStateOutputPort("equilibrium_points", self._eps)
        self.DeclareStateOutputPort("active_subtask", self._subtask)
        self.DeclareStateOutputPort("control_point", self._point)

    # ----- the update -----
    def _palms_W(self, context) -> tuple[np.ndarray, np.ndarray]:
        """(p_WP, v_WP) of the right and left palm, (2, 3) each, by Drake's kinematics at the plant's state."""
        self._plant.SetPositionsAndVelocities(self._plant_context, self._plant_state.Eval(context))
        p_W = np.array([frame.CalcPoseInWorld(self._plant_context).translation() for frame in self._palm_frames])
        v_W = np.array([frame.CalcSpatialVelocityInWorld(self._plant_context).translational()
                        for frame in self._palm_frames])
        return p_W, v_W

    def _write(self, context, state, sequencer_state: SequencerState, p_W: np.ndarray, v_W: np.ndarray,
               forces_before_W: np.ndarray | None) -> None:
        """Stores `sequencer_state` with the forces, EPs and logged signals it gives at the palms now."""
        t = context.get_time()
        forces, eps = self._sequencer.forces_and_eps(sequencer_state, t, p_W, v_W)
        before = forces if forces_before_W is None else forces_before_W
        state.get_mutable_abstract_state(self._sequencer_state).set_value(sequencer_state)
        state.get_mutable_abstract_state(self._command).set_value(ForceCommand(
            before, forces, t, sequencer_state.servo_from, self._sequencer.servo_glide(sequencer_state),
            sequencer_state.switched_s))
        state.get_mutable_discrete_state(self._eps).set_value(eps.ravel())
        state.get_mutable_discrete_state(self._subtask).set_value([self._sequencer.active_subtask(sequencer_state)])
        state.get_mutable_discrete_state(self._point).set_value([self._sequencer.control_point(sequencer_state)])

    def _initialize(self, context, state):
        """The forces of the initial posture, held until the first update (no ramp from zero)."""
        p_W, v_W = self._palms_W(context)
        self._write(context, state, context.get_abstract_state(self._sequencer_state).get_value(), p_W, v_W, None)

    def _update(self, context, state):
        """One reflex-loop tick: see the palms, step the sequencer, compute the field."""
        p_W, v_W = self._palms_W(context)
        previous = context.get_abstract_state(self._sequencer_state).get_value()
        stepped = self._sequencer.step(previous, context.get_time(), p_W, v_W)
        self._write(context, state, stepped, p_W, v_W, context.get_abstract_state(self._command).get_value().now_W)

    # ----- the per-step outputs -----
    def _calc_spatial_forces(self, context, output):
        """The force list for the plant: the first-order hold between the last two updates."""
        command = context.get_abstract_state(self._command).get_value()
        u = min(1.0, (context.get_time() - command.updated_s) / self._period_s)
        forces_W = command.before_W + u * (command.now_W - command.before_W)
        for force, f_W in zip(self._forces, forces_W, strict=True):
            force.F_Bq_W = SpatialForce(self._zero3, f_W)
        output.set_value(self._forces)

    def _calc_servo_desired_state(self, context, output):
        """[q_set; 0]: the servos' set-points on their glide now, at rest."""
        command = context.get_abstract_state(self._command).get_value()
        s = self._sequencer.glide_fraction_since(command.switched_s, context.get_time())
        self._servo_desired_state[:NUM_DOF] = command.servo_from + s * command.servo_turn
        output.SetFromVector(self._servo_desired_state)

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
        return self.GetMyContextFromRoot(root_context).get_abstract_state(self._command).get_value().now_W.copy()

    def servo_setpoints(self, root_context) -> np.ndarray:
        """The servos' position set-points now (20, rad, JOINT_NAMES order)."""
        return self._sequencer.servo_setpoints(self.sequencer_state(root_context), root_context.get_time())
