"""What a sequencer state commands, read without changing it: the fields' forces and EPs at the
hands as seen, and the servos' set-points; and the named state itself.

The state machine that moves from one state to the next is `sequencer.Sequencer`, a
`SequencerReadout` that also steps. Nothing here knows Drake's systems framework.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from adonis_drake.controllers.force_field.config import ForceFieldConfig
from adonis_drake.controllers.force_field.field_plan import FieldSubtask, ForceFieldPlan
from adonis_drake.controllers.force_field.law import (
    FieldLaw,
    PalmTarget,
    hand_field,
    palm_turn,
    smoothstep,
    tracking_force,
)
from adonis_drake.model import HANDS
from adonis_drake.planning.key_postures import minimum_jerk_fraction


@dataclass(frozen=True, eq=False)
class HandsSeen:
    """What the field sees at an update, world frame, rows right then left (m, m/s, rad/s)."""

    p_W: np.ndarray  # (2, 3) the palm centres
    v_W: np.ndarray  # (2, 3) their velocities
    e_W: np.ndarray  # (2, 3) the elbows (the forearms' origins)
    ve_W: np.ndarray  # (2, 3) their velocities
    R_WP: np.ndarray  # (2, 3, 3) the palm frames' orientations
    w_WP: np.ndarray  # (2, 3) their angular velocities


@dataclass(frozen=True, eq=False)
class FieldCommand:
    """What the fields apply, world frame, rows right then left."""

    palm_forces_W: np.ndarray  # (2, 3) N
    eps_W: np.ndarray  # (2, 3) the palms' combined EPs, m
    elbow_forces_W: np.ndarray  # (2, 3) N
    palm_torques_W: np.ndarray  # (2, 3) N m (zero in paper mode)


@dataclass(frozen=True, eq=False)
class Basis:
    """The fields pulling one moving hand toward its current point: the palm's D, and the basis the
    current one replaced (its EP and D); the same for the elbow's field and, in orientation mode,
    the palm's rotational basis (its target and the angle at the switch)."""

    previous_ep_W: np.ndarray  # (3,) the EP of the basis the current one replaced
    distance_m: float  # D of the current basis: the palm's distance from its point at the switch
    previous_distance_m: float  # D of the previous basis (0: a linear hold basis)
    elbow_previous_ep_W: np.ndarray | None = None  # None: no field at that elbow
    elbow_distance_m: float = 0.0
    elbow_previous_distance_m: float = 0.0
    turn_W: PalmTarget | None = None
    turn_previous_W: PalmTarget | None = None
    turn_angle_rad: float = 0.0
    turn_previous_angle_rad: float = 0.0


@dataclass(frozen=True, eq=False)
class SequencerState:
    """Where the dance is. Arrays are never changed in place: a step returns a new state."""

    started: bool  # the lead-in is over
    subtask_index: int  # index into the plan's subtasks; len(plan.subtasks) once the dance is done
    point_index: int  # the current control point of that subtask (of every hand it moves)
    switched_s: float  # when the current point was switched on, s
    hold_W: tuple[np.ndarray, np.ndarray]  # where the right and left palm are held while not dancing
    servo_from: np.ndarray  # (20,) the servo set-points (rad) at the switch: where their glide starts
    done_s: float | None  # when the last subtask ended, s
    timeouts: int  # control points abandoned so far
    # The moving hands' bases, right then left (None: that hand is held).
    bases: tuple[Basis | None, Basis | None] = (None, None)
    # The elbows and (orientation mode) palm orientations held, as the palms' hold_W (None: no field).
    elbow_hold_W: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
    turn_hold_W: tuple[PalmTarget | None, PalmTarget | None] = (None, None)
    subtask_started_s: float = 0.0  # when the current subtask began, s

    def __deepcopy__(self, memo):
        """Shared, not copied: the state is immutable (Drake copies abstract state on every update)."""
        return self


class SequencerReadout:
    """A plan's sequencing read at a state: what the fields and servos are told (module docstring)."""

    def __init__(self, plan: ForceFieldPlan, config: ForceFieldConfig, servo_setpoint: np.ndarray):
        self.plan = plan
        self.config = config
        self.law = FieldLaw(gain_N_s_m=config.field_gain_N_s_m, reach_time_s=config.reach_time_s,
                            bell_floor=config.bell_floor, final_gain_per_s=config.final_gain_per_s,
                            combination=config.combination)
        self.turn_law = config.turn_law()
        self.orientation = config.orientation_fields
        self._tracks = [[(HANDS.index(t.hand), t) for t in s.tracks()] for s in plan.subtasks]
        # Each subtask's law: its bases reach in reach_time_s, or share the subtask's duration.
        self._laws = [dataclasses.replace(self.law, reach_time_s=s.duration_s / len(s.points_W))
                      if config.reach_times == "dance" and s.duration_s > 0 else self.law for s in plan.subtasks]
        self._servo_setpoint = np.array(servo_setpoint, dtype=float)

    def initial_state(self) -> SequencerState:
        """Before the lead-in ends: both palms held where they start."""
        hold = (np.array(self.plan.hold_W["right"]), np.array(self.plan.hold_W["left"]))
        turn_hold = (None, None)
        if self.orientation:
            turn_hold = (self.plan.hold_turn_W["right"], self.plan.hold_turn_W["left"])
        return SequencerState(started=False, subtask_index=0, point_index=0, switched_s=0.0, hold_W=hold,
                              servo_from=self._servo_setpoint, done_s=None, timeouts=0, turn_hold_W=turn_hold)

    # ----- reading a state -----
    def dancing(self, s: SequencerState) -> bool:
        """Whether a subtask is being danced (not before the lead-in ends nor after the last)."""
        return s.started and s.subtask_index < len(self.plan.subtasks)

    def tracks(self, s: SequencerState) -> list[tuple[int, FieldSubtask]]:
        """(hand index, its points) of every hand the current subtask moves; empty when none."""
        return self._tracks[s.subtask_index] if self.dancing(s) else []

    def active_subtask(self, s: SequencerState) -> int:
        """The id of the subtask being danced, 0 before the first and after the last."""
        return self.plan.subtasks[s.subtask_index].id if self.dancing(s) else 0

    def control_point(self, s: SequencerState) -> int:
        """The index of the current control point in its subtask, -1 when none."""
        return s.point_index if self.dancing(s) else -1

    def rhythm(self, s: SequencerState):
        """The current subtask's Rhythm, or None (not oscillating, or not dancing)."""
        return self.plan.subtasks[s.subtask_index].rhythm if self.dancing(s) else None

    def forces_and_eps(self, s: SequencerState, t: float, seen: HandsSeen) -> FieldCommand:
        """What the fields apply at time t to the hands as seen."""
        forces, eps, elbow_forces, torques = (np.zeros((2, 3)) for _ in range(4))
        rhythm = self.rhythm(s)
        if rhythm is not None:
            return self._rhythm_command(s, t, seen, rhythm)
        moving = dict(self.tracks(s))
        law = self._laws[s.subtask_index] if moving else self.law
        for i in range(2):
            p, v, e, ve = seen.p_W[i], seen.v_W[i], seen.e_W[i], seen.ve_W[i]
            basis = s.bases[i]
            if i in moving:
                blend = self.config.blend_s
                w = smoothstep((t - s.switched_s) / blend) if blend > 0 else 1.0
                forces[i], eps[i] = hand_field(p, v, moving[i].points_W[s.point_index], basis.distance_m,
                                               basis.previous_ep_W, basis.previous_distance_m, w, law)
                elbow = self.elbow_target(s, i)
                if elbow is not None:
                    elbow_forces[i], _ = hand_field(e, ve, elbow, basis.elbow_distance_m, basis.elbow_previous_ep_W,
                                                    basis.elbow_previous_distance_m, w, law)
                if basis.turn_W is not None:
                    torques[i] = palm_turn(seen.R_WP[i], seen.w_WP[i], basis.turn_W, basis.turn_angle_rad,
                                           basis.turn_previous_W, basis.turn_previous_angle_rad, w, self.turn_law)
            else:
                forces[i], eps[i] = hand_field(p, v, s.hold_W[i], 0.0, None, 0.0, 1.0, self.law)
                if s.elbow_hold_W[i] is not None:
                    elbow_forces[i], _ = hand_field(e, ve, s.elbow_hold_W[i], 0.0, None, 0.0, 1.0, self.law)
                torques[i] = self._held_turn(s, i, seen)
        return FieldCommand(palm_forces_W=forces, eps_W=eps, elbow_forces_W=elbow_forces, palm_torques_W=torques)

    def _held_turn(self, s: SequencerState, i: int, seen: HandsSeen) -> np.ndarray:
        """The torque of hand i's held orientation (zero without one)."""
        if s.turn_hold_W[i] is None:
            return np.zeros(3)
        return palm_turn(seen.R_WP[i], seen.w_WP[i], s.turn_hold_W[i], 0.0, None, 0.0, 1.0, self.turn_law)

    def _rhythm_command(self, s: SequencerState, t: float, seen: HandsSeen, rhythm) -> FieldCommand:
        """An oscillating subtask: every palm and elbow EP on the rhythm's path, followed by a
        tracking basis; in orientation mode each palm turned to the rhythm's orientation."""
        points, velocities = rhythm.at(t - s.switched_s)
        turns = rhythm.palm_targets(t - s.switched_s) if self.orientation else None
        forces, elbow_forces, torques = (np.zeros((2, 3)) for _ in range(3))
        for i in range(2):
            forces[i] = tracking_force(seen.p_W[i], seen.v_W[i], points[i], velocities[i], self.law)
            if self._has_elbow_field(s, i):
                elbow_forces[i] = tracking_force(seen.e_W[i], seen.ve_W[i], points[2 + i], velocities[2 + i], self.law)
            if turns is not None:
                torques[i] = palm_turn(seen.R_WP[i], seen.w_WP[i], turns[i], 0.0, None, 0.0, 1.0, self.turn_law)
        return FieldCommand(palm_forces_W=forces, eps_W=points[:2].copy(), elbow_forces_W=elbow_forces,
                            palm_torques_W=torques)

    def _has_elbow_field(self, s: SequencerState, i: int) -> bool:
        """Whether hand i's elbow is pulled in the current subtask (held, or its points name elbows):
        an elbow that had no field gets none in an oscillation either (no force steps at its ends)."""
        track = dict(self.tracks(s)).get(i)
        return s.elbow_hold_W[i] is not None or (track is not None and bool(track.elbow_points_W))

    def elbow_target(self, s: SequencerState, i: int) -> np.ndarray | None:
        """Moving hand i's elbow EP at the current point, or None (not moving, or no elbow field)."""
        track = dict(self.tracks(s)).get(i)
        if track is None or not track.elbow_points_W:
            return None
        return track.elbow_points_W[s.point_index]

    def servo_glide(self, s: SequencerState) -> np.ndarray:
        """(20,) how far each servo set-point turns on the current glide, rad: to the current
        point's targets for the moving arms' servoed joints, 0 for the rest."""
        turn = np.zeros_like(s.servo_from)
        for _, track in self.tracks(s):
            for index, target in track.servo_targets[s.point_index].items():
                turn[index] = target - s.servo_from[index]
        return turn

    def glide_fraction_since(self, switched_s: float, t: float) -> float:
        """smoothstep of the time since a switch over `servo_glide_s`: how far a glide has come."""
        glide = self.config.servo_glide_s
        return smoothstep((t - switched_s) / glide) if glide > 0 else 1.0

    def servo_setpoints(self, s: SequencerState, t: float) -> np.ndarray:
        """The servos' position set-points (20, rad) at time t: the moving arms' servoed joints on
        their smoothstep glide from `servo_from` to the current point's targets, the rest held; in
        a rhythm, the rhythm's posture, the set-points' offset from it at the switch (where a
        subtask the field skipped left them) fading out over the rhythm at a minimum-jerk pace."""
        rhythm = self.rhythm(s)
        if rhythm is not None:
            tau = t - s.switched_s
            offset = s.servo_from - rhythm.posture(0.0)
            fade = minimum_jerk_fraction(min(max(tau / rhythm.duration_s, 0.0), 1.0))
            return rhythm.posture(tau) + (1.0 - fade) * offset
        return s.servo_from + self.glide_fraction_since(s.switched_s, t) * self.servo_glide(s)

    def servo_velocities(self, s: SequencerState, t: float) -> np.ndarray:
        """The set-points' rates (20, rad/s): the rhythm's in an oscillation, else zero (a glide's
        set-point is a position the PD holds, as in the paper)."""
        rhythm = self.rhythm(s)
        return np.zeros_like(s.servo_from) if rhythm is None else rhythm.velocity(t - s.switched_s)

