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

`Sequencer.step` is a pure function of (state, time, palms, elbows) -> state; `forces_and_eps` and
`servo_setpoints` read a state at a time. Nothing here knows Drake's systems framework.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from adonis_drake.controllers.force_field.config import ForceFieldConfig
from adonis_drake.controllers.force_field.control_points import ForceFieldPlan
from adonis_drake.controllers.force_field.law import FieldLaw, hand_field, smoothstep
from adonis_drake.model import HANDS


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
        self._hand = [HANDS.index(s.hand) for s in plan.subtasks]
        self._servo_setpoint = np.array(servo_setpoint, dtype=float)

    def initial_state(self) -> SequencerState:
        """Before the lead-in ends: both palms held where they start."""
        hold = (np.array(self.plan.hold_W["right"]), np.array(self.plan.hold_W["left"]))
        return SequencerState(started=False, subtask_index=0, point_index=0, switched_s=0.0,
                              previous_ep_W=hold[0], distance_m=0.0, previous_distance_m=0.0, hold_W=hold,
                              servo_from=self._servo_setpoint, done_s=None, timeouts=0)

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

    def forces_and_eps(self, s: SequencerState, t: float, p_W: np.ndarray, v_W: np.ndarray,
                       e_W: np.ndarray, ve_W: np.ndarray):
        """((2, 3) palm forces, N, (2, 3) EPs, m, and (2, 3) elbow forces, N), right then left, world
        frame, at time t, with the palms at p_W, v_W and the elbows at e_W, ve_W."""
        forces, eps, elbow_forces = np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, 3))
        moving = self.moving_hand(s)
        for i in range(2):
            if i == moving:
                blend = self.config.blend_s
                w = smoothstep((t - s.switched_s) / blend) if blend > 0 else 1.0
                sub = self.plan.subtasks[s.subtask_index]
                forces[i], eps[i] = hand_field(p_W[i], v_W[i], sub.points_W[s.point_index], s.distance_m,
                                               s.previous_ep_W, s.previous_distance_m, w, self.law)
                elbow = self.elbow_target(s)
                if elbow is not None:
                    elbow_forces[i], _ = hand_field(e_W[i], ve_W[i], elbow, s.elbow_distance_m, s.elbow_previous_ep_W,
                                                    s.elbow_previous_distance_m, w, self.law)
            else:
                forces[i], eps[i] = hand_field(p_W[i], v_W[i], s.hold_W[i], 0.0, None, 0.0, 1.0, self.law)
                if s.elbow_hold_W[i] is not None:
                    elbow_forces[i], _ = hand_field(e_W[i], ve_W[i], s.elbow_hold_W[i], 0.0, None, 0.0, 1.0, self.law)
        return forces, eps, elbow_forces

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
    def step(self, s: SequencerState, t: float, p_W: np.ndarray, v_W: np.ndarray, e_W: np.ndarray) -> SequencerState:
        """The state after the palms were seen at p_W, v_W and the elbows at e_W ((2, 3) each) at time t."""
        cfg = self.config
        if not s.started:
            if t < cfg.lead_in_s - 1e-9:
                return s
            return self._switch(dataclasses.replace(s, started=True), 0, 0, t, p_W, e_W)
        k = s.subtask_index
        if k >= len(self.plan.subtasks):
            return s
        points = self.plan.subtasks[k].points_W
        hand = self._hand[k]
        target = points[s.point_index]
        dist = float(np.linalg.norm(p_W[hand] - target))
        final = s.point_index == len(points) - 1
        if final:
            arrived = dist < cfg.reach_tolerance_m and float(np.linalg.norm(v_W[hand])) < cfg.reach_speed_m_s
        else:
            arrived = dist < cfg.via_tolerance_m
        timed_out = t - s.switched_s > cfg.timeout_s
        if not (arrived or timed_out):
            return s
        s = dataclasses.replace(s, servo_from=self.servo_setpoints(s, t))
        if arrived and not final:
            return self._switch(s, k, s.point_index + 1, t, p_W, e_W)
        hold, elbow_hold = list(s.hold_W), list(s.elbow_hold_W)
        hold[hand] = np.array(points[-1] if arrived else target)
        elbow = self.elbow_target(s)
        elbow_hold[hand] = None if elbow is None else np.array(elbow)
        s = dataclasses.replace(s, hold_W=tuple(hold), elbow_hold_W=tuple(elbow_hold),
                                timeouts=s.timeouts + (0 if arrived else 1))
        if k + 1 < len(self.plan.subtasks):
            return self._switch(s, k + 1, 0, t, p_W, e_W)
        return dataclasses.replace(s, subtask_index=k + 1, done_s=t)

    def _switch(self, s: SequencerState, k: int, j: int, t: float, p_W: np.ndarray, e_W: np.ndarray) -> SequencerState:
        """Switch on control point j of plan subtask k; the basis it replaces becomes the previous one
        (for the elbow too: where the elbow was held, or pulled, before)."""
        sub = self.plan.subtasks[k]
        hand = self._hand[k]
        elbows = sub.elbow_points_W or [None] * len(sub.points_W)
        if j == 0:
            previous, previous_distance = s.hold_W[hand], 0.0
            elbow_previous, elbow_previous_distance = s.elbow_hold_W[hand], 0.0
        else:
            previous, previous_distance = np.array(sub.points_W[j - 1]), s.distance_m
            elbow_previous, elbow_previous_distance = elbows[j - 1], s.elbow_distance_m
        elbow = elbows[j]
        if elbow is not None and elbow_previous is None:
            # This arm's first elbow field: blend in from a linear hold where the elbow is.
            elbow_previous, elbow_previous_distance = np.array(e_W[hand]), 0.0
        elbow_distance = 0.0 if elbow is None else float(np.linalg.norm(e_W[hand] - elbow))
        return dataclasses.replace(s, subtask_index=k, point_index=j, switched_s=t, previous_ep_W=previous,
                                   previous_distance_m=previous_distance,
                                   distance_m=float(np.linalg.norm(p_W[hand] - sub.points_W[j])),
                                   elbow_previous_ep_W=elbow_previous,
                                   elbow_previous_distance_m=elbow_previous_distance, elbow_distance_m=elbow_distance)

    def stop_time(self, s: SequencerState) -> float | None:
        """When the run may end: the last subtask's end plus the settling rest, or None while dancing."""
        return None if s.done_s is None else s.done_s + self.config.settle_s

    def max_duration_s(self, time_step_s: float) -> float:
        """An upper bound of the run's duration: every control point timing out."""
        n_points = sum(len(s.points_W) for s in self.plan.subtasks)
        period = 1.0 / self.config.field_rate_hz
        return self.config.lead_in_s + n_points * (self.config.timeout_s + period + time_step_s) + self.config.settle_s

