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

`Sequencer.step` is a pure function of (state, time, what the field sees) -> state;
`forces_and_eps` and `servo_setpoints` read a state at a time. Nothing here knows Drake's systems
framework.
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from adonis_drake.controllers.force_field.config import ForceFieldConfig
from adonis_drake.controllers.force_field.control_points import ForceFieldPlan
from adonis_drake.controllers.force_field.law import (
    FieldLaw,
    PalmTarget,
    hand_field,
    palm_turn,
    smoothstep,
    turn_to_target,
)
from adonis_drake.model import HANDS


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
class SequencerState:
    """Where the dance is. Arrays are never changed in place: a step returns a new state."""

    started: bool  # the lead-in is over
    subtask_index: int  # index into the plan's subtasks; len(plan.subtasks) once the dance is done
    point_index: int  # the current control point of that subtask
    switched_s: float  # when the current point was switched on, s
    previous_ep_W: np.ndarray  # (3,) the EP of the basis the current one replaced
    distance_m: float  # D of the current basis: the palm's distance from its point at the switch
    previous_distance_m: float  # D of the previous basis (0: a linear hold basis)
    hold_W: tuple[np.ndarray, np.ndarray]  # where the right and left palm are held while not dancing
    servo_from: np.ndarray  # (20,) the servo set-points (rad) at the switch: where their glide starts
    done_s: float | None  # when the last subtask ended, s
    timeouts: int  # control points abandoned so far
    # The elbow fields, as the palm's above (None: no field at that elbow).
    elbow_previous_ep_W: np.ndarray | None = None
    elbow_distance_m: float = 0.0
    elbow_previous_distance_m: float = 0.0
    elbow_hold_W: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
    # The rotational bases (orientation mode), as the palm's linear ones: the moving palm's target
    # and the one it replaced, with their angles at the switch, and the orientations held.
    turn_W: PalmTarget | None = None
    turn_previous_W: PalmTarget | None = None
    turn_angle_rad: float = 0.0
    turn_previous_angle_rad: float = 0.0
    turn_hold_W: tuple[PalmTarget | None, PalmTarget | None] = (None, None)

    def __deepcopy__(self, memo):
        """Shared, not copied: the state is immutable (Drake copies abstract state on every update)."""
        return self


class Sequencer:
    """Moves the EPs through a plan's control points (see the module docstring)."""

    def __init__(self, plan: ForceFieldPlan, config: ForceFieldConfig, servo_setpoint: np.ndarray):
        self.plan = plan
        self.config = config
        self.law = FieldLaw(gain_N_s_m=config.field_gain_N_s_m, reach_time_s=config.reach_time_s,
                            bell_floor=config.bell_floor, final_gain_per_s=config.final_gain_per_s,
                            combination=config.combination)
        self.turn_law = config.turn_law()
        self.orientation = config.orientation_fields
        self._hand = [HANDS.index(s.hand) for s in plan.subtasks]
        self._servo_setpoint = np.array(servo_setpoint, dtype=float)

    def initial_state(self) -> SequencerState:
        """Before the lead-in ends: both palms held where they start."""
        hold = (np.array(self.plan.hold_W["right"]), np.array(self.plan.hold_W["left"]))
        turn_hold = (None, None)
        if self.orientation:
            turn_hold = (self.plan.hold_turn_W["right"], self.plan.hold_turn_W["left"])
        return SequencerState(started=False, subtask_index=0, point_index=0, switched_s=0.0,
                              previous_ep_W=hold[0], distance_m=0.0, previous_distance_m=0.0, hold_W=hold,
                              servo_from=self._servo_setpoint, done_s=None, timeouts=0, turn_hold_W=turn_hold)

    # ----- reading a state -----
    def moving_hand(self, s: SequencerState) -> int | None:
        """Index in HANDS of the hand that is dancing, or None before and after the dance."""
        return self._hand[s.subtask_index] if s.started and s.subtask_index < len(self.plan.subtasks) else None

    def active_subtask(self, s: SequencerState) -> int:
        """The id of the subtask being danced, 0 before the first and after the last."""
        return self.plan.subtasks[s.subtask_index].id if self.moving_hand(s) is not None else 0

    def control_point(self, s: SequencerState) -> int:
        """The index of the current control point in its subtask, -1 when none."""
        return s.point_index if self.moving_hand(s) is not None else -1

    def forces_and_eps(self, s: SequencerState, t: float, seen: HandsSeen) -> FieldCommand:
        """What the fields apply at time t to the hands as seen."""
        forces, eps, elbow_forces, torques = (np.zeros((2, 3)) for _ in range(4))
        moving = self.moving_hand(s)
        for i in range(2):
            p, v, e, ve = seen.p_W[i], seen.v_W[i], seen.e_W[i], seen.ve_W[i]
            if i == moving:
                blend = self.config.blend_s
                w = smoothstep((t - s.switched_s) / blend) if blend > 0 else 1.0
                sub = self.plan.subtasks[s.subtask_index]
                forces[i], eps[i] = hand_field(p, v, sub.points_W[s.point_index], s.distance_m, s.previous_ep_W,
                                               s.previous_distance_m, w, self.law)
                elbow = self.elbow_target(s)
                if elbow is not None:
                    elbow_forces[i], _ = hand_field(e, ve, elbow, s.elbow_distance_m, s.elbow_previous_ep_W,
                                                    s.elbow_previous_distance_m, w, self.law)
                if s.turn_W is not None:
                    torques[i] = palm_turn(seen.R_WP[i], seen.w_WP[i], s.turn_W, s.turn_angle_rad, s.turn_previous_W,
                                           s.turn_previous_angle_rad, w, self.turn_law)
            else:
                forces[i], eps[i] = hand_field(p, v, s.hold_W[i], 0.0, None, 0.0, 1.0, self.law)
                if s.elbow_hold_W[i] is not None:
                    elbow_forces[i], _ = hand_field(e, ve, s.elbow_hold_W[i], 0.0, None, 0.0, 1.0, self.law)
                if s.turn_hold_W[i] is not None:
                    torques[i] = palm_turn(seen.R_WP[i], seen.w_WP[i], s.turn_hold_W[i], 0.0, None, 0.0, 1.0,
                                           self.turn_law)
        return FieldCommand(palm_forces_W=forces, eps_W=eps, elbow_forces_W=elbow_forces, palm_torques_W=torques)

    def elbow_target(self, s: SequencerState) -> np.ndarray | None:
        """The moving elbow's EP at the current point, or None (no hand moving, or no elbow field)."""
        if self.moving_hand(s) is None:
            return None
        elbows = self.plan.subtasks[s.subtask_index].elbow_points_W
        return elbows[s.point_index] if elbows else None

    def servo_glide(self, s: SequencerState) -> np.ndarray:
        """(20,) how far each servo set-point turns on the current glide, rad: to the current
        point's targets for the moving arm's servoed joints, 0 for the rest."""
        turn = np.zeros_like(s.servo_from)
        if self.moving_hand(s) is not None:
            for index, target in self.plan.subtasks[s.subtask_index].servo_targets[s.point_index].items():
                turn[index] = target - s.servo_from[index]
        return turn

    def glide_fraction_since(self, switched_s: float, t: float) -> float:
        """smoothstep of the time since a switch over `servo_glide_s`: how far a glide has come."""
        glide = self.config.servo_glide_s
        return smoothstep((t - switched_s) / glide) if glide > 0 else 1.0

    def servo_setpoints(self, s: SequencerState, t: float) -> np.ndarray:
        """The servos' position set-points (20, rad) at time t: the moving arm's servoed joints on
        their smoothstep glide from `servo_from` to the current point's targets, the rest held."""
        return s.servo_from + self.glide_fraction_since(s.switched_s, t) * self.servo_glide(s)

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
        points = self.plan.subtasks[k].points_W
        hand = self._hand[k]
        target = points[s.point_index]
        dist = float(np.linalg.norm(seen.p_W[hand] - target))
        final = s.point_index == len(points) - 1
        if final:
            arrived = dist < cfg.reach_tolerance_m and float(np.linalg.norm(seen.v_W[hand])) < cfg.reach_speed_m_s
            if self.orientation and arrived:
                arrived = self._whole_posture_reached(s, hand, seen)
        else:
            arrived = dist < cfg.via_tolerance_m and self._turned_within(s, hand, seen, cfg.via_turn_tolerance_deg)
        timed_out = t - s.switched_s > cfg.timeout_s
        if not (arrived or timed_out):
            return s
        s = dataclasses.replace(s, servo_from=self.servo_setpoints(s, t))
        if arrived and not final:
            return self._switch(s, k, s.point_index + 1, t, seen)
        hold, elbow_hold, turn_hold = list(s.hold_W), list(s.elbow_hold_W), list(s.turn_hold_W)
        hold[hand] = np.array(points[-1] if arrived else target)
        elbow = self.elbow_target(s)
        elbow_hold[hand] = None if elbow is None else np.array(elbow)
        turn_hold[hand] = s.turn_W
        s = dataclasses.replace(s, hold_W=tuple(hold), elbow_hold_W=tuple(elbow_hold), turn_hold_W=tuple(turn_hold),
                                timeouts=s.timeouts + (0 if arrived else 1))
        if k + 1 < len(self.plan.subtasks):
            return self._switch(s, k + 1, 0, t, seen)
        return dataclasses.replace(s, subtask_index=k + 1, done_s=t)

    def _turned_within(self, s: SequencerState, hand: int, seen: HandsSeen, tolerance_deg: float) -> bool:
        """Whether the moving palm is within `tolerance_deg` of its orientation (True without one)."""
        if s.turn_W is None:
            return True
        _, angle = turn_to_target(seen.R_WP[hand], s.turn_W)
        return angle <= math.radians(tolerance_deg)

    def _whole_posture_reached(self, s: SequencerState, hand: int, seen: HandsSeen) -> bool:
        """Orientation mode, at a subtask's last point with the palm in place: whether the palm is
        also turned to its orientation and the elbow (where a field pulls it) at its EP."""
        if not self._turned_within(s, hand, seen, self.config.turn_tolerance_deg):
            return False
        elbow = self.elbow_target(s)
        return elbow is None or float(np.linalg.norm(seen.e_W[hand] - elbow)) < self.config.reach_tolerance_m

    def _switch(self, s: SequencerState, k: int, j: int, t: float, seen: HandsSeen) -> SequencerState:
        """Switch on control point j of plan subtask k; the basis it replaces becomes the previous one
        (for the elbow and the palm's orientation too: where they were held, or pulled, before)."""
        sub = self.plan.subtasks[k]
        hand = self._hand[k]
        e_W = seen.e_W
        elbows = sub.elbow_points_W or [None] * len(sub.points_W)
        if j == 0:
            previous, previous_distance = s.hold_W[hand], 0.0
            elbow_previous, elbow_previous_distance = s.elbow_hold_W[hand], 0.0
            turn_previous, turn_previous_angle = s.turn_hold_W[hand], 0.0
        else:
            previous, previous_distance = np.array(sub.points_W[j - 1]), s.distance_m
            elbow_previous, elbow_previous_distance = elbows[j - 1], s.elbow_distance_m
            turn_previous, turn_previous_angle = s.turn_W, s.turn_angle_rad
        elbow = elbows[j]
        if elbow is not None and elbow_previous is None:
            # This arm's first elbow field: blend in from a linear hold where the elbow is.
            elbow_previous, elbow_previous_distance = np.array(e_W[hand]), 0.0
        elbow_distance = 0.0 if elbow is None else float(np.linalg.norm(e_W[hand] - elbow))
        turn, turn_angle = None, 0.0
        if self.orientation:
            named = sub.palm_targets_W[j] if sub.palm_targets_W else None
            turn = named if named is not None else turn_previous
            turn_angle = turn_to_target(seen.R_WP[hand], turn)[1]
        return dataclasses.replace(s, subtask_index=k, point_index=j, switched_s=t, previous_ep_W=previous,
                                   previous_distance_m=previous_distance,
                                   distance_m=float(np.linalg.norm(seen.p_W[hand] - sub.points_W[j])),
                                   elbow_previous_ep_W=elbow_previous,
                                   elbow_previous_distance_m=elbow_previous_distance, elbow_distance_m=elbow_distance,
                                   turn_W=turn, turn_previous_W=turn_previous, turn_angle_rad=turn_angle,
                                   turn_previous_angle_rad=turn_previous_angle)

    def stop_time(self, s: SequencerState) -> float | None:
        """When the run may end: the last subtask's end plus the settling rest, or None while dancing."""
        return None if s.done_s is None else s.done_s + self.config.settle_s

    def max_duration_s(self, time_step_s: float) -> float:
        """An upper bound of the run's duration: every control point timing out."""
        n_points = sum(len(s.points_W) for s in self.plan.subtasks)
        period = 1.0 / self.config.field_rate_hz
        return self.config.lead_in_s + n_points * (self.config.timeout_s + period + time_step_s) + self.config.settle_s

