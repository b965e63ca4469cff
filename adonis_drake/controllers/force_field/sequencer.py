"""The force field's sequencer: which control point each hand's field pulls toward, with named state.

The EP of the moving hand moves through its subtask's control points with feedback: it moves on
when the hand is within the tolerance (and, at the last point, slower than the speed threshold);
each point has a timeout, after which the subtask is abandoned (not reached) and the dance goes
on. For `blend_s` after a switch the previous and the new basis act together with smoothly
shifting weights, so the EP glides from one point to the next. The hand that is not dancing is
held by a linear basis at the last point it reached. Where a control point carries an elbow EP
(the points derived from the IK plan do), a field of the same law pulls the moving arm's elbow to
it, switched, blended and held with the palm's, so the arm takes the plan's posture, not only
its palm position; the hand force alone leaves the shoulder and elbow to the dynamics, and the
forearm took other ways (through the head). The moving arm's servoed joints turn to the
point's set-points by a smoothstep over `servo_glide_s` (a first-order glide, which starts with a
jump in set-point velocity, made subtasks 5-12 ten times jerkier).

In orientation mode (`orientation_fields`) a rotational basis at each palm turns it to the
orientation in force (the latest a point of the subtask names, else the one it holds), switched,
blended and held with the linear bases; a subtask's last point is then reached only with the whole
posture: the palm within the tolerances of its position and orientation, and the elbow within
`reach_tolerance_m` of its EP.

A two-hand subtask (co-activation) moves both hands' EPs through their points in lock-step: each
switch waits until both hands meet its condition, so the two arrive together. An oscillating
subtask (a rhythm) moves on by time: for its duration every EP follows the plan's rhythm with a
tracking basis (`law.tracking_force`) and the servos follow the rhythm's posture.

`Sequencer.step` is a pure function of (state, time, what the field sees) -> state;
`forces_and_eps` and `servo_setpoints` read a state at a time. Nothing here knows Drake's systems
framework.
"""

import dataclasses
import math

import numpy as np

from adonis_drake.controllers.force_field.field_plan import FieldSubtask
from adonis_drake.controllers.force_field.law import turn_to_target
from adonis_drake.controllers.force_field.readout import Basis, HandsSeen, SequencerReadout, SequencerState


class Sequencer(SequencerReadout):
    """Moves the EPs through a plan's control points (see the module docstring)."""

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
