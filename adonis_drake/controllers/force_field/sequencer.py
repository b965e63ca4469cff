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
from adonis_drake.controllers.force_field.law import (
    Pull,
    pull_ep,
    pull_force,
    pull_torque,
    smoothstep,
    tracking_force,
    turn_to_target,
)
from adonis_drake.model import HANDS
from adonis_drake.planning.field_plan import FieldSubtask, ForceFieldPlan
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
class HandPulls:
    """The bases on one hand: its palm's, its elbow's (None: no field at the elbow) and, in
    orientation mode, its palm's turn (None otherwise). A moving hand's pull its current point; a
    hand not dancing is held (size 0) where it was last put."""

    palm: Pull
    elbow: Pull | None = None
    turn: Pull | None = None


@dataclass(frozen=True, eq=False)
class SequencerState:
    """Where the dance is. Arrays are never changed in place: a step returns a new state."""

    started: bool  # the lead-in is over
    subtask_index: int  # index into the plan's subtasks; len(plan.subtasks) once the dance is done
    point_index: int  # the current control point of that subtask (of every hand it moves)
    switched_s: float  # when the current point was switched on, s
    hands: tuple[HandPulls, HandPulls]  # right, left
    servo_from: np.ndarray  # (20,) the servo set-points (rad) at the switch: where their glide starts
    done_s: float | None  # when the last subtask ended, s
    timeouts: int  # control points abandoned so far
    subtask_started_s: float = 0.0  # when the current subtask began, s
    touched_s: float | None = None  # when a touching subtask's last point was first reached, s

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
        """Before the lead-in ends: both palms held where they start (and turned as they start)."""
        hands = tuple(HandPulls(palm=Pull(np.array(self.plan.hold_W[h])),
                                turn=Pull(self.plan.hold_turn_W[h]) if self.orientation else None) for h in HANDS)
        return SequencerState(started=False, subtask_index=0, point_index=0, switched_s=0.0, hands=hands,
                              servo_from=self._servo_setpoint, done_s=None, timeouts=0)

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
        rhythm = self.rhythm(s)
        if rhythm is not None:
            return self._rhythm_command(s, t, seen, rhythm)
        # A held pull (size 0) is the law's linear part alone, whatever the subtask's reach time.
        law = self._laws[s.subtask_index] if self.dancing(s) else self.law
        blend = self.config.blend_s
        w = smoothstep((t - s.switched_s) / blend) if blend > 0 else 1.0
        forces, eps, elbow_forces, torques = (np.zeros((2, 3)) for _ in range(4))
        for i, hand in enumerate(s.hands):
            forces[i] = pull_force(seen.p_W[i], seen.v_W[i], hand.palm, w, law)
            eps[i] = pull_ep(hand.palm, w, law.combination)
            if hand.elbow is not None:
                elbow_forces[i] = pull_force(seen.e_W[i], seen.ve_W[i], hand.elbow, w, law)
            if hand.turn is not None:
                torques[i] = pull_torque(seen.R_WP[i], seen.w_WP[i], hand.turn, w, self.turn_law)
        return FieldCommand(palm_forces_W=forces, eps_W=eps, elbow_forces_W=elbow_forces, palm_torques_W=torques)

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
                torques[i] = pull_torque(seen.R_WP[i], seen.w_WP[i], Pull(turns[i]), 1.0, self.turn_law)
        return FieldCommand(palm_forces_W=forces, eps_W=points[:2].copy(), elbow_forces_W=elbow_forces,
                            palm_torques_W=torques)

    def _has_elbow_field(self, s: SequencerState, i: int) -> bool:
        """Whether hand i's elbow is pulled in the current subtask (held, or its points name elbows):
        an elbow that had no field gets none in an oscillation either (no force steps at its ends)."""
        track = dict(self.tracks(s)).get(i)
        return s.hands[i].elbow is not None or (track is not None and bool(track.elbow_points_W))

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
            turns = rhythm.palm_targets(rhythm.duration_s) if self.orientation else None
            hands = tuple(HandPulls(palm=Pull(end[i].copy()),
                                    elbow=Pull(end[2 + i].copy()) if self._has_elbow_field(s, i) else None,
                                    turn=Pull(turns[i]) if turns else hand.turn) for i, hand in enumerate(s.hands))
            return self._finish(dataclasses.replace(s, servo_from=self.servo_setpoints(s, t), hands=hands), k, True, t,
                                seen)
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
        if arrived and final and not timed_out and any(track.touch_press_m for _, track in tracks):
            if s.touched_s is None:  # a touch made: held for touch_hold_s before the next step
                return dataclasses.replace(s, touched_s=t)
            if t - s.touched_s < cfg.touch_hold_s - 1e-9:
                return s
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
            # A touch is reached on the body: within its press of the pressed palm (2 cm short of
            # it, the palm may still be in the air, and the next step would take it away untouched).
            tolerance = cfg.reach_tolerance_m
            if track.touch_press_m:
                tolerance = min(tolerance, track.touch_press_m)
            arrived = dist < tolerance and float(np.linalg.norm(seen.v_W[i])) < cfg.reach_speed_m_s
            return arrived and (not self.orientation or self._whole_posture_reached(s, i, seen))
        return dist < cfg.via_tolerance_m and self._turned_within(s, i, seen, cfg.via_turn_tolerance_deg)

    def _finish(self, s: SequencerState, k: int, arrived: bool, t: float, seen: HandsSeen, *,
                counts_timeout: bool = True) -> SequencerState:
        """Ends subtask k (reached, its point timed out, or its time up): its hands are held where it
        put them, and the next subtask starts (or the dance is done)."""
        hands = list(s.hands)
        for i, track in self._tracks[k]:
            palm = track.points_W[-1] if arrived else track.points_W[s.point_index]
            hands[i] = HandPulls(palm=Pull(np.array(palm)), elbow=_held(hands[i].elbow), turn=_held(hands[i].turn))
        abandoned = 0 if arrived or not counts_timeout else 1
        s = dataclasses.replace(s, hands=tuple(hands), timeouts=s.timeouts + abandoned)
        if k + 1 < len(self.plan.subtasks):
            return self._switch(s, k + 1, 0, t, seen)
        return dataclasses.replace(s, subtask_index=k + 1, done_s=t)

    def _turned_within(self, s: SequencerState, i: int, seen: HandsSeen, tolerance_deg: float) -> bool:
        """Whether moving palm i is within `tolerance_deg` of its orientation (True without one)."""
        turn = s.hands[i].turn
        return turn is None or turn_to_target(seen.R_WP[i], turn.target)[1] <= math.radians(tolerance_deg)

    def _whole_posture_reached(self, s: SequencerState, i: int, seen: HandsSeen) -> bool:
        """Orientation mode, at a subtask's last point with the palm in place: whether the palm is
        also turned to its orientation and the elbow (where a field pulls it) at its EP."""
        if not self._turned_within(s, i, seen, self.config.turn_tolerance_deg):
            return False
        elbow = s.hands[i].elbow
        return elbow is None or float(np.linalg.norm(seen.e_W[i] - elbow.target)) < self.config.reach_tolerance_m

    def _switch(self, s: SequencerState, k: int, j: int, t: float, seen: HandsSeen) -> SequencerState:
        """Switch on control point j of plan subtask k for each hand it moves; the basis it replaces
        becomes the previous one (for the elbow and the palm's orientation too: where they were
        held, or pulled, before). A rhythm has no bases: its hands follow its path."""
        started = t if j == 0 else s.subtask_started_s
        hands = list(s.hands)
        if self.plan.subtasks[k].rhythm is None:
            for i, track in self._tracks[k]:
                hands[i] = self._pulls(hands[i], i, track, j, seen)
        return dataclasses.replace(s, subtask_index=k, point_index=j, switched_s=t, hands=tuple(hands),
                                   subtask_started_s=started, touched_s=None)

    def _pulls(self, old: HandPulls, i: int, track: FieldSubtask, j: int, seen: HandsSeen) -> HandPulls:
        """Hand i's pulls toward point j of its track, replacing `old` (`_switch`)."""
        ep = track.points_W[j]
        palm = Pull(ep, float(np.linalg.norm(seen.p_W[i] - ep)), np.array(old.palm.target), old.palm.size)
        elbow_ep = track.elbow_points_W[j] if track.elbow_points_W else None
        elbow = None
        if elbow_ep is not None:
            # This arm's first elbow field blends in from a linear hold where the elbow is.
            previous = old.elbow or Pull(np.array(seen.e_W[i]))
            elbow = Pull(elbow_ep, float(np.linalg.norm(seen.e_W[i] - elbow_ep)), previous.target, previous.size)
        turn = None
        if self.orientation:
            named = track.palm_targets_W[j] if track.palm_targets_W else None
            target = named if named is not None else old.turn.target
            turn = Pull(target, turn_to_target(seen.R_WP[i], target)[1], old.turn.target, old.turn.size)
        return HandPulls(palm=palm, elbow=elbow, turn=turn)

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


def _held(pull: Pull | None) -> Pull | None:
    """A pull's target held (size 0, nothing blended), or None."""
    return None if pull is None else Pull(pull.target)
