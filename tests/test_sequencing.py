"""The force field's sequencing of primitives, on hand-made plans against what the semantics say:
a step moves on exactly when its goal predicate holds (every hand it moves, in lock-step) or when
its timeout expires; an oscillation moves on by time, its EPs following the rhythm; the hand
over of winner-take-all is the heavier basis alone."""

import dataclasses

import numpy as np
import pytest
from pydrake.trajectories import PiecewisePolynomial

from adonis_drake.controllers.force_field.config import ForceFieldConfig
from adonis_drake.controllers.force_field.law import combine
from adonis_drake.controllers.force_field.sequencer import HandsSeen, Sequencer
from adonis_drake.model import NUM_DOF
from adonis_drake.planning.field_plan import FieldSubtask, ForceFieldPlan
from adonis_drake.planning.field_rhythm import Rhythm

CFG = ForceFieldConfig(control_points_path="")
START = {"right": np.array([0.2, -0.3, 1.0]), "left": np.array([0.2, 0.3, 1.0])}


def _track(subtask_id: int, hand: str, *points) -> FieldSubtask:
    return FieldSubtask(id=subtask_id, hand=hand, points_W=[np.array(p, dtype=float) for p in points],
                        notes=[""] * len(points), servo_targets=[{} for _ in points])


def _seen(right, left, speed=0.0) -> HandsSeen:
    p = np.array([right, left], dtype=float)
    v = np.full((2, 3), speed / np.sqrt(3))
    return HandsSeen(p_W=p, v_W=v, e_W=p, ve_W=v, R_WP=np.array([np.eye(3)] * 2), w_WP=np.zeros((2, 3)))


def _started(subtasks) -> tuple[Sequencer, object]:
    plan = ForceFieldPlan(subtasks=subtasks, not_applicable=[], hold_W=START)
    sequencer = Sequencer(plan, CFG, np.zeros(NUM_DOF))
    state = sequencer.step(sequencer.initial_state(), CFG.lead_in_s, _seen(START["right"], START["left"]))
    return sequencer, state


def test_a_step_moves_on_exactly_when_its_goal_holds():
    """Subtask 1 (a via point, then the goal), then 2: the via is passed at the first update
    within via_tolerance, not one before; the goal needs the tolerance and the speed bound."""
    via, goal = [0.3, -0.3, 1.0], [0.4, -0.3, 1.0]
    sequencer, s = _started([_track(1, "right", via, goal), _track(2, "left", [0.3, 0.3, 1.0])])
    left = START["left"]
    near = np.array(via) + [CFG.via_tolerance_m * 1.01, 0, 0]
    assert sequencer.step(s, 1.0, _seen(near, left)).point_index == 0
    s = sequencer.step(s, 1.0, _seen(np.array(via) + [CFG.via_tolerance_m * 0.99, 0, 0], left))
    assert (s.point_index, s.switched_s) == (1, 1.0)
    at_goal = np.array(goal) + [CFG.reach_tolerance_m * 0.9, 0, 0]
    assert sequencer.active_subtask(sequencer.step(s, 1.5, _seen(at_goal, left, speed=2 * CFG.reach_speed_m_s))) == 1
    s = sequencer.step(s, 1.5, _seen(at_goal, left, speed=0.5 * CFG.reach_speed_m_s))
    assert sequencer.active_subtask(s) == 2 and s.timeouts == 0
    np.testing.assert_allclose(s.hands[0].palm.target, goal)  # the hand that is done is held at its goal


def test_a_touch_is_reached_only_on_the_body_within_its_press_of_the_pressed_palm_and_then_held():
    """A touch's goal is the plan's palm pressed TOUCH_PRESS_M into the body: 1 cm from it (within
    reach_tolerance_m, but still in the air) the step goes on; within the press the touch is made,
    held touch_hold_s, and then the step moves on (at the first update after the hold)."""
    from adonis_drake.evaluation.contact import TOUCH_MIN_HOLD_S
    from adonis_drake.planning.plan_geometry import TOUCH_PRESS_M

    goal = [0.4, -0.3, 1.0]
    touch = dataclasses.replace(_track(1, "right", goal), touch_press_m=TOUCH_PRESS_M)
    sequencer, s = _started([touch, _track(2, "left", [0.3, 0.3, 1.0])])
    left, slow = START["left"], 0.5 * CFG.reach_speed_m_s
    assert TOUCH_PRESS_M < 0.01 < CFG.reach_tolerance_m
    assert sequencer.active_subtask(sequencer.step(s, 1.5, _seen(np.array(goal) + [0.01, 0, 0], left, slow))) == 1
    on_body = _seen(np.array(goal) + [0.9 * TOUCH_PRESS_M, 0, 0], left, slow)
    s = sequencer.step(s, 1.5, on_body)
    assert sequencer.active_subtask(s) == 1 and s.touched_s == 1.5  # made: now held
    assert CFG.touch_hold_s >= TOUCH_MIN_HOLD_S  # held as long as the touch measure judges it over
    assert sequencer.active_subtask(sequencer.step(s, 1.5 + 0.99 * CFG.touch_hold_s, on_body)) == 1
    s = sequencer.step(s, 1.5 + CFG.touch_hold_s, on_body)
    assert sequencer.active_subtask(s) == 2 and s.timeouts == 0 and s.touched_s is None


def test_a_step_that_touches_nothing_is_not_held_on_arrival():
    """Only a touch is held: a reach to the same point without one moves on at its arrival."""
    goal = [0.4, -0.3, 1.0]
    sequencer, s = _started([_track(1, "right", goal), _track(2, "left", [0.3, 0.3, 1.0])])
    s = sequencer.step(s, 1.5, _seen(np.array(goal), START["left"], 0.5 * CFG.reach_speed_m_s))
    assert sequencer.active_subtask(s) == 2 and s.touched_s is None


def test_a_step_moves_on_when_its_timeout_expires_and_counts_it():
    sequencer, s = _started([_track(1, "right", [0.4, -0.3, 1.0]), _track(2, "left", [0.3, 0.3, 1.0])])
    far = _seen(START["right"], START["left"])
    assert sequencer.active_subtask(sequencer.step(s, CFG.lead_in_s + CFG.timeout_s, far)) == 1
    s = sequencer.step(s, CFG.lead_in_s + CFG.timeout_s + 1e-3, far)
    assert sequencer.active_subtask(s) == 2 and s.timeouts == 1


def test_two_hands_together_move_on_only_when_both_have_arrived():
    """Co-activation in lock-step: one hand at its goal is not enough."""
    main = _track(1, "right", [0.4, -0.05, 1.1])
    main.other = _track(1, "left", [0.4, 0.05, 1.1])
    sequencer, s = _started([main, _track(2, "left", [0.3, 0.3, 1.0])])
    assert [i for i, _ in sequencer.tracks(s)] == [0, 1]
    assert sequencer.active_subtask(sequencer.step(s, 1.0, _seen([0.4, -0.05, 1.1], START["left"]))) == 1
    s = sequencer.step(s, 1.0, _seen([0.4, -0.05, 1.1], [0.4, 0.05, 1.1]))
    assert sequencer.active_subtask(s) == 2
    # The left hand's pull in subtask 2 hands over from its hold at subtask 1's goal.
    np.testing.assert_allclose(s.hands[1].palm.previous, [0.4, 0.05, 1.1])
    assert s.hands[1].palm.previous_size == 0.0


def test_an_oscillation_moves_on_by_time_with_its_eps_on_the_rhythm():
    """A rhythm of 2 s: before its end it stays, whatever the hands do; its palms' EPs are the
    rhythm's points at the time since it began; at its end each hand is held where it ends."""
    times = np.linspace(0.0, 2.0, 21)
    points = np.vstack([np.array([0.3 + 0.05 * np.sin(np.pi * t), -0.3, 1.0, 0.3, 0.3, 1.0,
                                  0.1, -0.3, 1.1, 0.1, 0.3, 1.1]) for t in times]).T
    rhythm = Rhythm(duration_s=2.0, q=PiecewisePolynomial.ZeroOrderHold([0.0, 2.0], np.zeros((NUM_DOF, 2))),
                    points_W=PiecewisePolynomial.CubicShapePreserving(times, points, True))
    main = _track(1, "right", points[:3, -1])
    main.rhythm = rhythm
    sequencer, s = _started([main, _track(2, "left", [0.3, 0.3, 1.0])])
    t0 = s.switched_s
    seen = _seen(START["right"], START["left"])
    assert sequencer.active_subtask(sequencer.step(s, t0 + 2.0 - 1e-3, seen)) == 1
    np.testing.assert_allclose(sequencer.forces_and_eps(s, t0 + 0.5, seen).eps_W[0], points[:3, 5], atol=1e-9)
    s = sequencer.step(s, t0 + 2.0, seen)
    assert sequencer.active_subtask(s) == 2
    np.testing.assert_allclose(s.hands[0].palm.target, points[:3, -1], atol=1e-9)


@pytest.mark.parametrize("w", [0.2, 0.49, 0.51, 0.9])
def test_winner_take_all_applies_the_heavier_part_only(w):
    previous, current = np.array([1.0, 2.0, 3.0]), np.array([-4.0, 0.5, 2.0])
    # (The vector sum's meaning, a field whose equilibrium is the weighted mean of the EPs, is
    # test_force_field's oracle.)
    assert np.array_equal(combine(previous, current, w, "winner_take_all"), current if w >= 0.5 else previous)


def test_a_subtask_of_the_plan_with_a_timeout_is_not_confused_by_a_lock_step_partner():
    """The timeout of a two-hand step counts for both hands: both are held where their point was."""
    main = _track(1, "right", [0.4, -0.05, 1.1])
    main.other = _track(1, "left", [0.4, 0.05, 1.1])
    sequencer, s = _started([main, _track(2, "left", [0.3, 0.3, 1.0])])
    s = sequencer.step(s, CFG.lead_in_s + CFG.timeout_s + 1e-3, _seen(START["right"], START["left"]))
    assert s.timeouts == 1
    # The right hand is held; the left, moving on in subtask 2, hands over from its hold.
    right, left = s.hands
    np.testing.assert_allclose([right.palm.target, left.palm.previous], [[0.4, -0.05, 1.1], [0.4, 0.05, 1.1]])
    assert right.palm.previous is None and left.palm.previous_size == 0.0
    assert dataclasses.replace(s).subtask_index == 1


def test_a_step_timed_by_time_moves_on_at_its_duration_not_at_its_goal():
    """move_on: time: the goal reached early does not end the step, nor does a point's timeout;
    it ends exactly when its duration is up, holding the hand at its goal; a step's own timeout
    replaces the controller's."""
    timed = dataclasses.replace(_track(1, "right", [0.4, -0.3, 1.0]), move_on="time", duration_s=1.5)
    sequencer, s = _started([timed, dataclasses.replace(_track(2, "left", [0.3, 0.3, 1.0]), timeout_s=0.5)])
    t0 = s.subtask_started_s
    at_goal = _seen([0.4, -0.3, 1.0], START["left"])
    assert sequencer.active_subtask(sequencer.step(s, t0 + 1.5 - 1e-3, at_goal)) == 1
    s = sequencer.step(s, t0 + 1.5, at_goal)
    assert sequencer.active_subtask(s) == 2 and s.timeouts == 0
    np.testing.assert_allclose(s.hands[0].palm.target, [0.4, -0.3, 1.0])
    assert sequencer.active_subtask(sequencer.step(s, t0 + 1.5 + 0.5, at_goal)) == 2
    assert sequencer.step(s, t0 + 1.5 + 0.5 + 1e-3, at_goal).timeouts == 1  # its own 0.5 s, not 4 s


@pytest.mark.parametrize("changes,expect", [({"ep_motion": "wobble"}, "unknown mode 'wobble'"),
                                            ({"ep_motion": "trajectory"}, "an EP trajectory follows the plan"),
                                            ({"reach_times": "sometimes"}, "unknown mode 'sometimes'")])
def test_the_fields_motion_modes_are_checked(changes, expect):
    from adonis_drake.tasks import TaskError

    config = dataclasses.replace(ForceFieldConfig(), **changes)  # the paper's control-point file by default
    with pytest.raises(TaskError, match=expect) as info:
        config.validate()
    assert info.value.field == next(iter(changes))


@pytest.mark.oracle
def test_a_palm_paced_ep_trajectory_covers_the_palms_path_at_the_minimum_jerk_pace():
    """ep_pace: palm on the plan's detour of subtask 6: along the rhythm, the moving (left) palm's
    arc length over its total is 10u^3 - 15u^4 + 6u^5 at u = t / T (Flash & Hogan's
    single bell), measured here by forward kinematics of the rhythm's posture; the path is the
    plan's (the same end postures)."""
    from adonis_drake.controllers.plan import shared_postures
    from adonis_drake.model import REPO_ROOT, make_adonis_diagram
    from adonis_drake.planning.field_rhythm import make_rhythm
    from adonis_drake.tasks import load_task

    _, adonis = make_adonis_diagram()
    task = load_task(REPO_ROOT / "tasks" / "macarena_ik.yaml")
    postures = shared_postures(task)
    key, T = postures.key_posture(6), 2.0
    rhythm = make_rhythm(adonis, postures.goal_posture(5), key, T, pace_hand="left")
    context = adonis.plant.CreateDefaultContext()
    t = np.linspace(0.0, T, 401)
    palms = []
    for tau in t:
        adonis.plant.SetPositions(context, rhythm.posture(tau))
        palms.append(adonis.palm_frame("left").CalcPoseInWorld(context).translation())
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(palms, axis=0), axis=1))])
    u = t / T
    np.testing.assert_allclose(arc / arc[-1], u**3 * (10 - 15 * u + 6 * u**2), atol=0.01)
    np.testing.assert_allclose(rhythm.posture(T), postures.goal_posture(6), atol=1e-9)
    np.testing.assert_allclose(rhythm.posture(0.0), postures.goal_posture(5), atol=1e-9)
