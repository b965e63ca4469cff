"""Dances written in motor primitives (paper Section 8: "primitive parametric behaviors ...
seamlessly integrated by sequencing and co-activation"), read into typed dataclasses.

A primitive dance is a sequence of steps, one after another; each step does one primitive:

- `Reach`: an achievement goal, a hand's palm to a Cartesian target (a landmark of the body plus
  an offset in the torso frame);
- `Posture`: an achievement goal, joint targets for some joints (optionally with the palm normal
  pointing down or up in the world);
- `Oscillate`: a maintenance goal, joints oscillating about their centres with a frequency,
  amplitudes, phases and a number of cycles, with a smooth onset and offset;
- `LookAt`: the head's gaze, toward a palm or a landmark, co-active with the other parts of a
  `Together` (the neck turns; the planner solves its angles at the step's postures);
- `Together`: co-activation, its parts superposed with weights (e.g. both hands at once, or an
  oscillation on top of held reaches);
- `WinnerTakeAll`: of its parts, the one of larger weight acts.

`compile_dance` turns the steps into the dance the controllers run (`schema.Task`), one subtask a
step: a Reach or Posture is its goal; a Together's parts give each hand its goal at the same time
(two parts on one hand superpose: the weighted mean of their targets, which is the equilibrium of
the weighted sum of two convergent fields of equal stiffness) and an oscillation its weight times
the amplitude; a WinnerTakeAll compiles its heaviest part alone; an Oscillate alone keeps the
posture and oscillates about its centres.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import dataclasses
import pathlib
import typing
from dataclasses import dataclass, field

import numpy as np

from adonis_drake.model import ARM_JOINTS, HANDS, JOINT_NAMES, LANDMARK_NAMES
from adonis_drake.tasks.schema import GAZE_PALMS, Gaze, Goal, Oscillate, Subtask, Task
from adonis_drake.tasks.yaml_loading import field_error, field_line, is_finite_number, required

MOVE_ON = ("time", "goal")


@dataclass
class Reach:
    """A hand's palm to a Cartesian target: a body landmark plus an offset in the torso frame (m)."""

    hand: str = required("")
    landmark: str = required("")
    offset_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    palm_normal_T: list[float] = field(default_factory=list)  # torso frame; empty: facing the body
    touch: str = ""  # the body the palm touches there (e.g. head, pelvis, left_hand); empty: none


@dataclass
class Posture:
    """Joint targets for some joints (degrees, by joint name); the palm normal optionally down or up."""

    hand: str = required("")
    joints_deg: dict[str, float] = required(default_factory=dict)
    palm_normal: str = ""


@dataclass
class LookAt:
    """The head's gaze: the eyes toward a palm ("right_palm", "left_palm") or a landmark plus an
    offset in the torso frame (m), as far as the neck allows; a part of a `Together`."""

    at: str = required("")
    offset_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


Part = typing.Union[Reach, Posture, Oscillate, LookAt]  # noqa: UP007  (Drake's loader reads typing.Union)


@dataclass
class Together:
    """Co-activation: every part acts at once, superposed with `weights` (one per part; all 1 when
    empty, which is allowed only when no two parts drive the same hand)."""

    parts: list[Part] = required(default_factory=list)
    weights: list[float] = field(default_factory=list)


@dataclass
class WinnerTakeAll:
    """Of the parts, the one of larger weight acts alone."""

    parts: list[Part] = required(default_factory=list)
    weights: list[float] = required(default_factory=list)


Primitive = typing.Union[Reach, Posture, Oscillate, LookAt, Together, WinnerTakeAll]  # noqa: UP007


@dataclass
class Step:
    """One step of the sequence: a primitive with its id, wording and timing."""

    id: int = required(0)  # 1-based position in the dance, as the paper numbers the subtasks
    description: str = ""
    duration_s: float = required(0.0)  # nominal duration, s
    do: Primitive = required(default_factory=Reach)
    # "goal": the next step starts when this one's goal predicate holds (or at `timeout_s`);
    # "time": after `duration_s`. Controllers timed by the clock (joint torque) always use the time;
    # an oscillating step always lasts its cycles.
    move_on: str = "goal"
    timeout_s: float = 0.0  # per control point, s; 0: the controller's own (ForceFieldConfig.timeout_s)


@dataclass
class PrimitiveDance:
    """A dance file in primitives: the steps, in order."""

    name: str = ""
    source: str = ""
    steps: list[Step] = required(default_factory=list)


@dataclass
class CompiledTask(Task):
    """A `Task` compiled from a primitive dance: its errors name the steps of the file, each by its
    place, its id and its line (the places count from 0, the ids as the dancer wrote them)."""

    step_lines: list[int | None] = field(default_factory=list)  # each step's line in the dance file

    def field_path(self, k: int, goal: bool = False) -> str:
        return f"steps[{k}]" + (".do" if goal else "")

    def where(self, k: int, goal: bool = False) -> str:
        line = self.step_lines[k] if k < len(self.step_lines) else None
        return f"{self.field_path(k, goal)} (step id {self.subtasks[k].id}" + (f", line {line})" if line else ")")

    def where_goal(self, k: int, hand_index: int) -> str:
        return f"steps[{k}].do"


def _hand_of(part) -> str | None:
    return getattr(part, "hand", None) if isinstance(part, (Reach, Posture)) else None


def superpose(values: list, weights: list[float]) -> np.ndarray:
    """The superposition of parts acting on one thing: the weighted mean of their values (targets,
    EPs). For convergent fields of equal stiffness k the sum of w_i k (x_i - p) is
    (sum w) k (x_mean - p): the superposed field converges to the weighted mean."""
    w = np.asarray(weights, dtype=float)
    return np.tensordot(w, np.asarray(values, dtype=float), axes=1) / float(w.sum())


def winner(parts: list, weights: list[float]):
    """Winner-take-all: the part of larger weight (the first of equal ones)."""
    return parts[int(np.argmax(np.asarray(weights, dtype=float)))]


def validate_primitive(part, path, where: str, limits_deg: dict[str, tuple[float, float]] | None) -> None:
    """The checks a primitive needs besides what the goal checks of the compiled dance do."""
    if isinstance(part, (Reach, Posture)) and part.hand not in HANDS:
        raise field_error(path, f"{where}.hand", f"unknown hand {part.hand!r}; expected one of {list(HANDS)}")
    if isinstance(part, Oscillate):
        _validate_oscillation(part, path, where, limits_deg)
    if isinstance(part, LookAt):
        targets = [*GAZE_PALMS, *LANDMARK_NAMES]
        if part.at not in targets:
            raise field_error(path, f"{where}.at", f"unknown gaze target {part.at!r}; expected one of {targets}")
        if len(part.offset_T_m) != 3 or not all(map(is_finite_number, part.offset_T_m)):
            raise field_error(path, f"{where}.offset_T_m",
                              f"expected 3 finite numbers (m, torso frame), got {part.offset_T_m!r}")
    if isinstance(part, (Together, WinnerTakeAll)):
        if len(part.parts) < 2:
            raise field_error(path, f"{where}.parts", "expected at least two parts to combine")
        if part.weights and (len(part.weights) != len(part.parts)
                             or not all(is_finite_number(w) and w >= 0 for w in part.weights)
                             or not any(w > 0 for w in part.weights)):
            raise field_error(path, f"{where}.weights", f"expected one finite weight >= 0 per part "
                              f"({len(part.parts)}), not all 0, got {part.weights!r}")
        for i, sub in enumerate(part.parts):
            validate_primitive(sub, path, f"{where}.parts[{i}]", limits_deg)
        if isinstance(part, Together):
            hands = [h for h in map(_hand_of, part.parts) if h is not None]
            for hand in set(hands):
                if hands.count(hand) > 1 and not part.weights:
                    raise field_error(path, f"{where}.weights",
                                      f"two parts drive the {hand} hand: give weights to say how they superpose")
            if sum(isinstance(sub, Oscillate) for sub in part.parts) > 1:
                raise field_error(path, f"{where}.parts", "expected at most one !Oscillate among the parts "
                                  "(one oscillation may move several joints)")
            if sum(isinstance(sub, LookAt) for sub in part.parts) > 1:
                raise field_error(path, f"{where}.parts", "expected at most one !LookAt among the parts "
                                  "(the head looks at one thing)")


def _validate_oscillation(osc: Oscillate, path, where: str, limits_deg) -> None:
    # How fast is too fast depends on the joints and the controller that moves them: checked with the
    # scenario (sim.scenario.check_oscillation_rates).
    if not is_finite_number(osc.frequency_hz) or not osc.frequency_hz > 0:
        raise field_error(path, f"{where}.frequency_hz", f"expected a frequency > 0 Hz, got {osc.frequency_hz!r}")
    if not isinstance(osc.cycles, int) or isinstance(osc.cycles, bool) or osc.cycles < 1:
        raise field_error(path, f"{where}.cycles", f"expected a whole number of cycles >= 1, got {osc.cycles!r}")
    if not is_finite_number(osc.ramp_cycles) or not 0 < osc.ramp_cycles <= osc.cycles / 2:
        raise field_error(path, f"{where}.ramp_cycles", "expected smooth onset and offset ramps of more than 0 "
                          f"and at most cycles / 2 = {osc.cycles / 2:g} cycles each, got {osc.ramp_cycles!r}")
    if osc.hand not in ("", *HANDS):
        raise field_error(path, f"{where}.hand", f"expected one of {list(HANDS)} or empty, got {osc.hand!r}")
    if not osc.amplitudes_deg:
        raise field_error(path, f"{where}.amplitudes_deg", "expected at least one joint to oscillate")
    # Each table's names are checked before the tables against each other: a joint misspelled in
    # amplitudes_deg is named there, not where phases_deg or centers_deg spell it right.
    for label, table in (("amplitudes_deg", osc.amplitudes_deg), ("phases_deg", osc.phases_deg),
                         ("centers_deg", osc.centers_deg)):
        for name, value in table.items():
            if name not in JOINT_NAMES:
                raise field_error(path, f"{where}.{label}.{name}",
                                  f"unknown joint; valid joints are {list(JOINT_NAMES)}")
            if not is_finite_number(value) or (label == "amplitudes_deg" and value <= 0):
                raise field_error(path, f"{where}.{label}.{name}",
                                  f"expected a finite angle in degrees{' > 0' if label == 'amplitudes_deg' else ''}, "
                                  f"got {value!r}")
    for name in (*osc.phases_deg, *osc.centers_deg):
        if name not in osc.amplitudes_deg:
            raise field_error(path, f"{where}.phases_deg.{name}" if name in osc.phases_deg
                              else f"{where}.centers_deg.{name}", "names a joint the oscillation does not move")
    if limits_deg is not None:  # a centre not named is where the step begins: the planner checks it
        for name, amplitude in ((n, a) for n, a in osc.amplitudes_deg.items() if n in osc.centers_deg):
            centre, (lo, hi) = osc.centers_deg[name], limits_deg[name]
            if centre - amplitude < lo - 1e-9 or centre + amplitude > hi + 1e-9:
                raise field_error(path, f"{where}.amplitudes_deg.{name}",
                                  f"{centre:g} +- {amplitude:g} deg leaves the joint's limits [{lo:g}, {hi:g}] deg")


def _goal_of(part) -> Goal:
    if isinstance(part, Reach):
        return Goal(kind="cartesian", landmark=part.landmark, offset_T_m=list(part.offset_T_m),
                    palm_normal_T=list(part.palm_normal_T), touch=part.touch)
    return Goal(kind="joint_posture", joints_deg=dict(part.joints_deg), palm_normal=part.palm_normal)


def _superposed_goal(parts: list, weights: list[float], path, where: str) -> Goal:
    """One hand's goal from its weighted parts (`superpose`): Reaches to one landmark give the
    weighted mean offset; Postures of the same joints the weighted mean angles."""
    first = parts[0]
    if all(isinstance(p, Reach) and p.landmark == first.landmark for p in parts):
        offset = superpose([p.offset_T_m for p in parts], weights)
        return Goal(kind="cartesian", landmark=first.landmark, offset_T_m=[float(x) for x in offset],
                    palm_normal_T=list(first.palm_normal_T), touch=first.touch)
    if all(isinstance(p, Posture) and set(p.joints_deg) == set(first.joints_deg) for p in parts):
        names = list(first.joints_deg)
        angles = superpose([[p.joints_deg[n] for n in names] for p in parts], weights)
        return Goal(kind="joint_posture", joints_deg={n: float(a) for n, a in zip(names, angles, strict=True)},
                    palm_normal=first.palm_normal)
    raise field_error(path, f"{where}.parts", f"the parts on the {first.hand} hand superpose only as !Reach parts "
                      "to one landmark or !Posture parts of the same joints (their weighted mean)")


def _oscillation_hand(osc: Oscillate) -> str:
    if osc.hand:
        return osc.hand
    for hand in HANDS:
        if any(name in ARM_JOINTS[hand] for name in osc.amplitudes_deg):
            return hand
    return HANDS[0]


def _subtask(step: Step, path, where: str) -> Subtask:
    """The subtask one step compiles to (module docstring)."""
    do = step.do
    if isinstance(do, WinnerTakeAll):
        do = winner(do.parts, do.weights)
    parts, weights = ([do], [1.0]) if not isinstance(do, Together) else (do.parts, do.weights or [1.0] * len(do.parts))
    if isinstance(do, LookAt) or not any(not isinstance(p, LookAt) for p in parts):
        raise field_error(path, where, "a !LookAt turns the head while the hands move or hold: put it among "
                          "the parts of a !Together with a !Reach, !Posture or !Oscillate")
    oscillation, gaze, by_hand = None, None, {}
    for part, weight in zip(parts, weights, strict=True):
        if weight == 0:
            continue  # a part of weight 0 does not act
        if isinstance(part, LookAt):
            gaze = Gaze(at=part.at, offset_T_m=list(part.offset_T_m))
        elif isinstance(part, Oscillate):
            scaled = {n: weight * a for n, a in part.amplitudes_deg.items()}
            oscillation = dataclasses.replace(part, amplitudes_deg=scaled)
        else:
            by_hand.setdefault(part.hand, []).append((part, weight))
    goals = {hand: _goal_of(ps[0][0]) if len(ps) == 1 else _superposed_goal([p for p, _ in ps], [w for _, w in ps],
                                                                              path, where)
             for hand, ps in by_hand.items()}
    if oscillation is not None and abs(step.duration_s - oscillation.duration_s) > 1e-3:
        raise field_error(path, f"{where[:-len('.do')]}.duration_s", f"an oscillating step lasts its cycles / "
                          f"frequency_hz = {oscillation.duration_s:g} s, got {step.duration_s!r}")
    if oscillation is not None and _oscillation_hand(oscillation) not in goals:
        # The oscillating arm is the step's moving hand (its row in subtasks.csv), a held hand the
        # other; its goal is the posture it oscillates about: the centres named, else where it is.
        hand = _oscillation_hand(oscillation)
        goals = {hand: Goal(kind="joint_posture", joints_deg=dict(oscillation.centers_deg)), **goals}
    hands = list(goals)
    return Subtask(id=step.id, description=step.description, hand=hands[0], duration_s=step.duration_s,
                   goal=goals[hands[0]], other_goal=goals[hands[1]] if len(hands) > 1 else None,
                   oscillation=oscillation, gaze=gaze, move_on=step.move_on, timeout_s=step.timeout_s)


def compile_dance(dance: PrimitiveDance, path=None, *,
                  limits_deg: dict[str, tuple[float, float]] | None = None) -> CompiledTask:
    """The dance the controllers run: one subtask per step (module docstring). Every step is
    validated first, naming the file's field and line."""
    if not dance.steps:
        raise field_error(path, "steps", "the dance is empty; expected at least one step")
    for k, step in enumerate(dance.steps):
        validate_primitive(step.do, path, f"steps[{k}].do", limits_deg)
        if step.move_on not in MOVE_ON:
            raise field_error(path, f"steps[{k}].move_on", f"expected one of {list(MOVE_ON)}, got {step.move_on!r}")
        if not is_finite_number(step.timeout_s) or step.timeout_s < 0:
            raise field_error(path, f"steps[{k}].timeout_s",
                              f"expected a finite time >= 0 s (0: the controller's), got {step.timeout_s!r}")
    subtasks = [_subtask(step, path, f"steps[{k}].do") for k, step in enumerate(dance.steps)]
    known = path is not None and pathlib.Path(path).is_file()
    lines = [field_line(path, f"steps[{k}]") if known else None for k in range(len(subtasks))]
    return CompiledTask(name=dance.name, source=dance.source, subtasks=subtasks, step_lines=lines)
