"""The dance as data: typed dataclasses for Drake's YAML loader (paper Section 4).

A task is a sequence of subtasks, each moving one hand toward a goal in the frame that suits it:
a joint-space posture (optionally with the palm normal pointing down or up in the world), or a
Cartesian palm target at a body landmark plus an offset in the torso frame. A subtask compiled
from motor primitives (`tasks.primitives`) may also move the other hand to its own goal at the
same time (co-activation) and carry a maintenance goal: joints oscillating (`Oscillate`).
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import math
import typing
from dataclasses import dataclass, field

from adonis_drake.tasks.yaml_loading import required

GOAL_KINDS = ("joint_posture", "cartesian")
PALM_NORMALS = ("", "down", "up")
# What a gaze may look at besides the body's landmarks: a palm centre, wherever the hand is.
GAZE_PALMS = ("right_palm", "left_palm")


@dataclass
class Goal:
    """Where the moving hand must get to by the end of the subtask."""

    # "joint_posture" (subtasks 1-4) or "cartesian" (5-12).
    kind: str = required("")
    # joint_posture: goal angles of the joints that matter, degrees, by joint name.
    joints_deg: dict[str, float] = field(default_factory=dict)
    # joint_posture: "down" or "up" if the palm normal must point that way in the world, else "".
    palm_normal: str = ""
    # cartesian: the landmark the palm centre goes to (see model.LANDMARK_NAMES).
    landmark: str = ""
    # cartesian: offset of the target from the landmark, m, in the torso frame.
    offset_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # cartesian: the palm normal's direction in the torso frame (e.g. [0, 1, 0] for the right palm
    # facing left, toward the other hand in a clap); empty: facing the body at the target.
    palm_normal_T: list[float] = field(default_factory=list)
    # cartesian: the body the palm touches at the target (a TOUCHABLE_BODY_NAMES body, not of its
    # own arm): the planner puts the palm on that body's surface nearest the target, a few
    # millimetres into it, and lets the pair meet near there; empty: the palm keeps clear.
    touch: str = ""


def _quintic(x: float) -> float:
    """0 -> 1 with zero first and second derivatives at both ends (the minimum-jerk profile)."""
    x = min(1.0, max(0.0, x))
    return x ** 3 * (10.0 - 15.0 * x + 6.0 * x ** 2)


@dataclass
class Oscillate:
    """A maintenance goal: joints oscillating as centre + amplitude sin(2 pi f t + phase) for a whole
    number of cycles, each about the angle it has when the step begins unless `centers_deg` names
    another. Over the first `ramp_cycles` the amplitude ramps in while the joints move from where
    they are to their centres, over the last it ramps out (minimum-jerk ramps: position, velocity and
    acceleration are continuous where the oscillation starts and ends)."""

    amplitudes_deg: dict[str, float] = field(default_factory=dict)
    frequency_hz: float = 0.0
    cycles: int = 0
    phases_deg: dict[str, float] = field(default_factory=dict)  # by joint, 0 where not named
    # by joint; a joint not named oscillates about where the step finds it (a wave of a raised arm)
    centers_deg: dict[str, float] = field(default_factory=dict)
    ramp_cycles: float = 0.5
    # The hand whose palm the report measures (its jerk); "": the arm whose joints oscillate, else right.
    hand: str = ""

    @property
    def duration_s(self) -> float:
        """cycles / frequency, s."""
        return self.cycles / self.frequency_hz

    def envelope(self, t: float) -> float:
        """The amplitude's factor at time t since the start (0 -> 1 -> 0)."""
        ramp = self.ramp_cycles / self.frequency_hz
        return _quintic(t / ramp) * _quintic((self.duration_s - t) / ramp)

    def onset(self, t: float) -> float:
        """How far (0 -> 1) the joints have moved from where they began to their centres at time t:
        a minimum-jerk move over the first ramp."""
        return _quintic(t * self.frequency_hz / self.ramp_cycles)

    def angles_rad(self, t: float, start_rad: dict[str, float]) -> dict[str, float]:
        """Each oscillating joint's angle at time t since the start, rad, from `start_rad` (its angle
        when the oscillation began)."""
        to_centre = self.onset(t)
        out = {}
        for name, amplitude in self.amplitudes_deg.items():
            centre = math.radians(self.centers_deg[name]) if name in self.centers_deg else start_rad[name]
            phase = math.radians(self.phases_deg.get(name, 0.0))
            base = start_rad[name] + to_centre * (centre - start_rad[name])
            out[name] = base + math.radians(amplitude) * self.envelope(t) * math.sin(
                2 * math.pi * self.frequency_hz * t + phase)
        return out


@dataclass
class Gaze:
    """The head's gaze over a subtask: the eyes turn toward a palm (wherever it is at the subtask's
    postures) or a landmark plus an offset in the torso frame, as far as the neck allows."""

    at: str = required("")  # one of GAZE_PALMS or a landmark (model.LANDMARK_NAMES)
    offset_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class Subtask:
    """One step of the dance."""

    id: int = required(0)  # 1-based position in the dance, as the paper numbers them
    description: str = ""  # the paper's wording
    hand: str = required("")  # the moving hand: "right" or "left"
    duration_s: float = required(0.0)  # nominal duration, s
    goal: Goal = required(default_factory=Goal)
    # Co-activation: the other hand's goal, reached at the same time (None: it holds still).
    other_goal: typing.Optional[Goal] = None  # noqa: UP045  (Drake's loader reads typing.Optional)
    # A maintenance goal for the whole subtask, on top of the goals (which the hands then keep).
    oscillation: typing.Optional[Oscillate] = None  # noqa: UP045
    # Where the head looks while the subtask goes on (None: the neck keeps its angles).
    gaze: typing.Optional[Gaze] = None  # noqa: UP045
    # Feedback-timed controllers (the force field): "goal", move on when the goal holds (or a point
    # times out after `timeout_s`, 0: the controller's own); "time", after `duration_s`.
    move_on: str = "goal"
    timeout_s: float = 0.0

    @property
    def other_hand(self) -> str:
        """The hand that is not `hand`."""
        return "left" if self.hand == "right" else "right"

    def hand_goals(self) -> list[tuple[str, Goal]]:
        """(hand, goal) of every hand with a goal in this subtask, `hand` first."""
        return [(self.hand, self.goal)] + ([(self.other_hand, self.other_goal)] if self.other_goal else [])


@dataclass
class Task:
    """A dance: an ordered list of subtasks."""

    name: str = ""
    source: str = ""  # where the wording and timing come from
    subtasks: list[Subtask] = required(default_factory=list)

    def subtask(self, subtask_id: int) -> Subtask:
        """The subtask with this id."""
        for s in self.subtasks:
            if s.id == subtask_id:
                return s
        raise KeyError(subtask_id)

    def field_path(self, k: int, goal: bool = False) -> str:
        """The file field of subtask k (and of its goal), to name its fields in errors."""
        return f"subtasks[{k}]" + (".goal" if goal else "")

    def where(self, k: int, goal: bool = False) -> str:
        """Subtask k (and its goal) as an error names the whole of it."""
        return self.field_path(k, goal)

    def where_goal(self, k: int, hand_index: int) -> str:
        """The file field of the goal of the hand_index-th hand of subtask k (`Subtask.hand_goals`)."""
        return f"subtasks[{k}]." + ("other_goal" if hand_index else "goal")

    @property
    def duration_s(self) -> float:
        """Sum of the nominal durations, s."""
        return sum(s.duration_s for s in self.subtasks)
