"""The force field's sequencer (the package docstring's step 3): which control point each hand's
field pulls toward, with named, immutable state.

Choices the page does not spell out: the moving arm's elbow is pulled to the plan's elbow where a
point carries one (the palm force alone leaves shoulder and elbow to the dynamics, and the forearm
took other ways, through the head); the servoed joints glide to a point's set-points by smoothstep
over `servo_glide_s` (a first-order glide starts with a jump in set-point velocity and made
subtasks 5-12 ten times jerkier); an oscillating subtask moves on by time, its EPs and set-points
following the plan's rhythm with tracking bases (`law.tracking_force`). Nothing here knows Drake.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from adonis_drake.controllers.force_field.config import ForceFieldConfig
from adonis_drake.controllers.force_field.field_plan import FieldSubtask, ForceFieldPlan
from adonis_drake.controllers.force_field.law import (
    PalmTarget,
    hand_field,
    palm_turn,
    smoothstep,
    tracking_force,
    turn_to_target,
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


class Sequencer:
    """Moves the EPs through a plan's control points, and reads what a state commands (module docstring)."""

    def __init__(self, plan: ForceFieldPlan, config: ForceFieldConfig, servo_setpoint: np.ndarray):
        self.plan = plan
        self.config = config
        self.law = config.field_law()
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


    # ----- the transitions -----
    def step(self, s: SequencerState, t: float, seen: HandsSeen) -> SequencerState:
        """The state after the hands were seen at time t."""
        cfg = self.config
        if not s.started:
            if t < cfg.lead_in_s - 1e-9:
                return s
            return self._switch(dataclasses.replace(s, started=True), 0, 0, t, seen)
        k = s.subtask_index
        if k >= len(self.plan.subtasks):
            return s
        rhythm = self.plan.subtasks[k].rhythm
        if rhythm is not None:
            if t - s.switched_s < rhythm.duration_s - 1e-9:
                return s
            # Every hand followed the rhythm: each is held where it put it.
            end, _ = rhythm.at(rhythm.duration_s)
            s = dataclasses.replace(
                s, servo_from=self.servo_setpoints(s, t), hold_W=(end[0].copy(), end[1].copy()),
                elbow_hold_W=tuple(end[2 + i].copy() if self._has_elbow_field(s, i) else None for i in range(2)),
                turn_hold_W=tuple(rhythm.palm_targets(rhythm.duration_s)) if self.orientation else s.turn_hold_W)
            return self._finish(s, k, True, t, seen)
        tracks = self._tracks[k]
        sub = self.plan.subtasks[k]
        final = s.point_index == len(tracks[0][1].points_W) - 1
        if sub.move_on == "time" and t - s.subtask_started_s >= sub.duration_s - 1e-9:
            # By time: each hand is held at its current point (the goal once it is on its last).
            return self._finish(dataclasses.replace(s, servo_from=self.servo_setpoints(s, t)), k, final, t, seen,
                                counts_timeout=False)
        arrived = all(self._arrived(s, i, track, seen, final) for i, track in tracks)
        if sub.move_on == "time" and final:
            arrived = False  # the goal is held until the step's time is up
        timed_out = t - s.switched_s > (sub.timeout_s or cfg.timeout_s) and sub.move_on != "time"
        if not (arrived or timed_out):
            return s
        s = dataclasses.replace(s, servo_from=self.servo_setpoints(s, t))
        if arrived and not final:
            return self._switch(s, k, s.point_index + 1, t, seen)
        return self._finish(s, k, arrived, t, seen)

    def _arrived(self, s: SequencerState, i: int, track: FieldSubtask, seen: HandsSeen, final: bool) -> bool:
        """Whether hand i meets the condition of its current point (module docstring)."""
        cfg = self.config
        dist = float(np.linalg.norm(seen.p_W[i] - track.points_W[s.point_index]))
        if final:
            arrived = dist < cfg.reach_tolerance_m and float(np.linalg.norm(seen.v_W[i])) < cfg.reach_speed_m_s
            return arrived and (not self.orientation or self._whole_posture_reached(s, i, seen))
        return dist < cfg.via_tolerance_m and self._turned_within(s, i, seen, cfg.via_turn_tolerance_deg)

    def _finish(self, s: SequencerState, k: int, arrived: bool, t: float, seen: HandsSeen, *,
                counts_timeout: bool = True) -> SequencerState:
        """Ends subtask k (reached, its point timed out, or its time up): its hands are held where it
        put them, and the next subtask starts (or the dance is done)."""
        hold, elbow_hold, turn_hold = list(s.hold_W), list(s.elbow_hold_W), list(s.turn_hold_W)
        for i, track in self._tracks[k]:
            hold[i] = np.array(track.points_W[-1] if arrived else track.points_W[s.point_index])
            elbow = self.elbow_target(s, i)
            elbow_hold[i] = None if elbow is None else np.array(elbow)
            if s.bases[i] is not None:
                turn_hold[i] = s.bases[i].turn_W
        s = dataclasses.replace(s, hold_W=tuple(hold), elbow_hold_W=tuple(elbow_hold), turn_hold_W=tuple(turn_hold),
                                timeouts=s.timeouts + (0 if arrived or not counts_timeout else 1), bases=(None, None))
        if k + 1 < len(self.plan.subtasks):
            return self._switch(s, k + 1, 0, t, seen)
        return dataclasses.replace(s, subtask_index=k + 1, done_s=t)

    def _turned_within(self, s: SequencerState, i: int, seen: HandsSeen, tolerance_deg: float) -> bool:
        """Whether moving palm i is within `tolerance_deg` of its orientation (True without one)."""
        turn = s.bases[i].turn_W if s.bases[i] is not None else None
        if turn is None:
            return True
        _, angle = turn_to_target(seen.R_WP[i], turn)
        return angle <= math.radians(tolerance_deg)

    def _whole_posture_reached(self, s: SequencerState, i: int, seen: HandsSeen) -> bool:
        """Orientation mode, at a subtask's last point with the palm in place: whether the palm is
        also turned to its orientation and the elbow (where a field pulls it) at its EP."""
        if not self._turned_within(s, i, seen, self.config.turn_tolerance_deg):
            return False
        elbow = self.elbow_target(s, i)
        return elbow is None or float(np.linalg.norm(seen.e_W[i] - elbow)) < self.config.reach_tolerance_m

    def _switch(self, s: SequencerState, k: int, j: int, t: float, seen: HandsSeen) -> SequencerState:
        """Switch on control point j of plan subtask k for each hand it moves; the basis it replaces
        becomes the previous one (for the elbow and the palm's orientation too: where they were
        held, or pulled, before). A rhythm has no bases: its hands follow its path."""
        started = t if j == 0 else s.subtask_started_s
        if self.plan.subtasks[k].rhythm is not None:
            return dataclasses.replace(s, subtask_index=k, point_index=0, switched_s=t, bases=(None, None),
                                       subtask_started_s=started)
        bases = list(s.bases)
        for i, track in self._tracks[k]:
            bases[i] = self._basis(s, i, track, j, seen)
        return dataclasses.replace(s, subtask_index=k, point_index=j, switched_s=t, bases=tuple(bases),
                                   subtask_started_s=started)

    def _basis(self, s: SequencerState, i: int, track: FieldSubtask, j: int, seen: HandsSeen) -> Basis:
        """Hand i's basis for point j of its track (`_switch`)."""
        e_W = seen.e_W
        elbows = track.elbow_points_W or [None] * len(track.points_W)
        old = s.bases[i]
        if j == 0 or old is None:  # the subtask's first point, or switched on from a hold
            previous, previous_distance = s.hold_W[i], 0.0
            elbow_previous, elbow_previous_distance = s.elbow_hold_W[i], 0.0
            turn_previous, turn_previous_angle = s.turn_hold_W[i], 0.0
        else:
            previous, previous_distance = np.array(track.points_W[j - 1]), old.distance_m
            elbow_previous, elbow_previous_distance = elbows[j - 1], old.elbow_distance_m
            turn_previous, turn_previous_angle = old.turn_W, old.turn_angle_rad
        elbow = elbows[j]
        if elbow is not None and elbow_previous is None:
            # This arm's first elbow field: blend in from a linear hold where the elbow is.
            elbow_previous, elbow_previous_distance = np.array(e_W[i]), 0.0
        elbow_distance = 0.0 if elbow is None else float(np.linalg.norm(e_W[i] - elbow))
        turn, turn_angle = None, 0.0
        if self.orientation:
            named = track.palm_targets_W[j] if track.palm_targets_W else None
            turn = named if named is not None else turn_previous
            turn_angle = turn_to_target(seen.R_WP[i], turn)[1]
        return Basis(previous_ep_W=previous, previous_distance_m=previous_distance,
                     distance_m=float(np.linalg.norm(seen.p_W[i] - track.points_W[j])),
                     elbow_previous_ep_W=elbow_previous, elbow_previous_distance_m=elbow_previous_distance,
                     elbow_distance_m=elbow_distance, turn_W=turn, turn_previous_W=turn_previous,
                     turn_angle_rad=turn_angle, turn_previous_angle_rad=turn_previous_angle)

    def stop_time(self, s: SequencerState) -> float | None:
        """When the run may end: the last subtask's end plus the settling rest, or None while dancing."""
        return None if s.done_s is None else s.done_s + self.config.settle_s

    def max_duration_s(self, time_step_s: float) -> float:
        """An upper bound of the run's duration: every control point timing out, every rhythm run."""
        period = 1.0 / self.config.field_rate_hz
        total = self.config.lead_in_s + self.config.settle_s
        for s in self.plan.subtasks:
            if s.rhythm is not None or s.move_on == "time":
                total += s.duration_s + period + time_step_s
            else:
                total += len(s.points_W) * ((s.timeout_s or self.config.timeout_s) + period + time_step_s)
        return total
