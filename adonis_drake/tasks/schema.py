"""The dance as data: typed dataclasses for Drake's YAML loader (paper Section 4).

A task is a sequence of subtasks, each moving one hand toward a goal in the frame that suits it:
a joint-space posture (optionally with the palm normal pointing down or up in the world), or a
Cartesian palm target at a body landmark plus an offset in the torso frame.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
from dataclasses import dataclass, field

from adonis_drake.tasks.yaml_loading import required

GOAL_KINDS = ("joint_posture", "cartesian")
PALM_NORMALS = ("", "down", "up")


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


@dataclass
class Subtask:
    """One step of the dance."""

    id: int = required(0)  # 1-based position in the dance, as the paper numbers them
    description: str = ""  # the paper's wording
    hand: str = required("")  # the moving hand: "right" or "left"
    duration_s: float = required(0.0)  # nominal duration, s
    goal: Goal = required(default_factory=Goal)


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

    def where(self, k: int, goal: bool = False) -> str:
        """The file field of subtask k (and of its goal) for error messages."""
        return f"subtasks[{k}]" + (".goal" if goal else "")

    @property
    def duration_s(self) -> float:
        """Sum of the nominal durations, s."""
        return sum(s.duration_s for s in self.subtasks)
