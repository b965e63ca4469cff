"""Dances written in motor primitives (paper Section 8: "primitive parametric behaviors ...
seamlessly integrated by sequencing and co-activation"), read into typed dataclasses.

A primitive dance is a sequence of steps, one after another; each step does one primitive:

- `Reach`: an achievement goal, a hand's palm to a Cartesian target (a landmark of the body plus
  an offset in the torso frame);
- `Posture`: an achievement goal, joint targets for some joints (optionally with the palm normal
  pointing down or up in the world);
- `Oscillate`: a maintenance goal, joints oscillating about their centres with a frequency,
  amplitudes, phases and a number of cycles, with a smooth onset and offset;
- `Together`: co-activation, its parts superposed with weights (e.g. both hands at once, or an
  oscillation on top of held reaches);
- `WinnerTakeAll`: of its parts, the one of larger weight acts.

`compile_dance` turns the steps the controllers realise today (Reach and Posture, one hand a step)
into the dance both controllers run (`schema.Task`), with the same goals as the subtask format;
the others are validated in full and refused at compile time with a clear error until the
controllers realise them (the motor-primitives issue, in progress).
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import typing
from dataclasses import dataclass, field

from adonis_drake.model import HANDS, JOINT_NAMES
from adonis_drake.tasks.schema import Goal, Subtask, Task
from adonis_drake.tasks.yaml_loading import field_error, is_finite_number, required

# The fastest oscillation a step may ask for, Hz. The slowest servo that an oscillation drives is
# the waist's: kp 800 N m/rad on the trunk's ~3.7 kg m^2 is a natural frequency of 2.3 Hz, and a
# PD tracks a sinusoid to within ~10% in amplitude only well below it.
MAX_OSCILLATION_HZ = 1.0
MOVE_ON = ("time", "goal")


@dataclass
class Reach:
    """A hand's palm to a Cartesian target: a body landmark plus an offset in the torso frame (m)."""

    hand: str = required("")
    landmark: str = required("")
    offset_T_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class Posture:
    """Joint targets for some joints (degrees, by joint name); the palm normal optionally down or up."""

    hand: str = required("")
    joints_deg: dict[str, float] = required(default_factory=dict)
    palm_normal: str = ""


@dataclass
class Oscillate:
    """Joints oscillating about centre + amplitude sin(2 pi f t + phase), for a whole number of
    cycles, with amplitudes ramped in and out over `ramp_cycles` cycles each."""

    amplitudes_deg: dict[str, float] = required(default_factory=dict)
    frequency_hz: float = required(0.0)
    cycles: int = required(0)
    phases_deg: dict[str, float] = field(default_factory=dict)  # by joint, 0 where not named
    centers_deg: dict[str, float] = field(default_factory=dict)  # by joint, 0 where not named
    ramp_cycles: float = 0.5


Part = typing.Union[Reach, Posture, Oscillate]  # noqa: UP007  (Drake's loader reads typing.Union)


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


Primitive = typing.Union[Reach, Posture, Oscillate, Together, WinnerTakeAll]  # noqa: UP007


@dataclass
class Step:
    """One step of the sequence: a primitive with its id, wording and timing."""

    id: int = required(0)  # 1-based position in the dance, as the paper numbers the subtasks
    description: str = ""
    duration_s: float = required(0.0)  # nominal duration, s
    do: Primitive = required(default_factory=Reach)
    # "goal": the next step starts when this one's goal predicate holds (or at `timeout_s`);
    # "time": after `duration_s`. Controllers timed by the clock (joint torque) always use the time.
    move_on: str = "goal"
    timeout_s: float = 4.0


@dataclass
class PrimitiveDance:
    """A dance file in primitives: the steps, in order."""

    name: str = ""
    source: str = ""
    steps: list[Step] = required(default_factory=list)


@dataclass
class CompiledTask(Task):
    """A `Task` compiled from a primitive dance: its errors name the steps of the file."""

    def where(self, k: int, goal: bool = False) -> str:
        return f"steps[{k}]" + (".do" if goal else "")


def _hand_of(part) -> str | None:
    return getattr(part, "hand", None)


def validate_primitive(part, path, where: str, limits_deg: dict[str, tuple[float, float]] | None) -> None:
    """The checks a primitive needs besides what the goal checks of the compiled dance do."""
    if isinstance(part, (Reach, Posture)) and part.hand not in HANDS:
        raise field_error(path, f"{where}.hand", f"unknown hand {part.hand!r}; expected one of {list(HANDS)}")
    if isinstance(part, Oscillate):
        _validate_oscillation(part, path, where, limits_deg)
    if isinstance(part, (Together, WinnerTakeAll)):
        if len(part.parts) < 2:
            raise field_error(path, f"{where}.parts", "expected at least two parts to combine")
        if part.weights and (len(part.weights) != len(part.parts)
                             or not all(is_finite_number(w) and w >= 0 for w in part.weights)):
            raise field_error(path, f"{where}.weights",
                              f"expected one finite weight >= 0 per part ({len(part.parts)}), got {part.weights!r}")
        for i, sub in enumerate(part.parts):
            validate_primitive(sub, path, f"{where}.parts[{i}]", limits_deg)
        if isinstance(part, Together) and not part.weights:
            hands = [h for h in map(_hand_of, part.parts) if h is not None]
            for hand in set(hands):
                if hands.count(hand) > 1:
                    raise field_error(path, f"{where}.weights",
                                      f"two parts drive the {hand} hand: give weights to say how they superpose")


def _validate_oscillation(osc: Oscillate, path, where: str, limits_deg) -> None:
    if not is_finite_number(osc.frequency_hz) or not 0 < osc.frequency_hz <= MAX_OSCILLATION_HZ:
        raise field_error(path, f"{where}.frequency_hz",
                          f"expected a frequency in (0, {MAX_OSCILLATION_HZ:g}] Hz (the waist servo's natural "
                          f"frequency is 2.3 Hz; a PD follows only well below it), got {osc.frequency_hz!r}")
    if not isinstance(osc.cycles, int) or isinstance(osc.cycles, bool) or osc.cycles < 1:
        raise field_error(path, f"{where}.cycles", f"expected a whole number of cycles >= 1, got {osc.cycles!r}")
    if not is_finite_number(osc.ramp_cycles) or not 0 <= osc.ramp_cycles <= osc.cycles / 2:
        raise field_error(path, f"{where}.ramp_cycles",
                          f"expected onset and offset ramps of 0 to cycles / 2 cycles each, got {osc.ramp_cycles!r}")
    if not osc.amplitudes_deg:
        raise field_error(path, f"{where}.amplitudes_deg", "expected at least one joint to oscillate")
    for name in (*osc.phases_deg, *osc.centers_deg):
        if name not in osc.amplitudes_deg:
            raise field_error(path, f"{where}.phases_deg.{name}" if name in osc.phases_deg
                              else f"{where}.centers_deg.{name}", "names a joint the oscillation does not move")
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
    if limits_deg is not None:
        for name, amplitude in osc.amplitudes_deg.items():
            centre, (lo, hi) = osc.centers_deg.get(name, 0.0), limits_deg[name]
            if centre - amplitude < lo - 1e-9 or centre + amplitude > hi + 1e-9:
                raise field_error(path, f"{where}.amplitudes_deg.{name}",
                                  f"{centre:g} +- {amplitude:g} deg leaves the joint's limits [{lo:g}, {hi:g}] deg")


def compile_dance(dance: PrimitiveDance, path=None, *,
                  limits_deg: dict[str, tuple[float, float]] | None = None) -> CompiledTask:
    """The dance the controllers run: one subtask per step. Every step is validated first; a step
    whose primitive the controllers do not realise yet (Oscillate, Together, WinnerTakeAll) is
    refused naming it."""
    if not dance.steps:
        raise field_error(path, "steps", "the dance is empty; expected at least one step")
    for k, step in enumerate(dance.steps):
        validate_primitive(step.do, path, f"steps[{k}].do", limits_deg)
        if step.move_on not in MOVE_ON:
            raise field_error(path, f"steps[{k}].move_on", f"expected one of {list(MOVE_ON)}, got {step.move_on!r}")
        if not is_finite_number(step.timeout_s) or step.timeout_s <= 0:
            raise field_error(path, f"steps[{k}].timeout_s", f"expected a finite time > 0 s, got {step.timeout_s!r}")
    subtasks = []
    for k, step in enumerate(dance.steps):
        do = step.do
        if isinstance(do, Reach):
            goal = Goal(kind="cartesian", landmark=do.landmark, offset_T_m=list(do.offset_T_m))
        elif isinstance(do, Posture):
            goal = Goal(kind="joint_posture", joints_deg=dict(do.joints_deg), palm_normal=do.palm_normal)
        else:
            raise field_error(path, f"steps[{k}].do",
                              f"!{type(do).__name__} is validated but no controller realises it yet (the "
                              "motor-primitives issue is in progress): a step may be a !Reach or a !Posture")
        subtasks.append(Subtask(id=step.id, description=step.description, hand=do.hand, duration_s=step.duration_s,
                                goal=goal))
    return CompiledTask(name=dance.name, source=dance.source, subtasks=subtasks)
