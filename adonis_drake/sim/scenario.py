"""Scenario files: one YAML per run (dance, controller and its config, plant, outputs), loaded with
Drake's `yaml_load_typed` into dataclasses with defaults, as Drake's `examples/hardware_sim` does.

The controller is a tagged union over the registry's config types: `controller: !ForceFieldConfig`
selects the force field, and the mapping under the tag sets any of its fields. Relative paths in a
scenario file (`dance_path`, `controller.postures_path`, `controller.control_points_path`) are
resolved against the scenario file's folder. Everything is validated, naming the file, the field
and its line, before a diagram is built.
"""

# No `from __future__ import annotations`: Drake's typed YAML loader reads the real field types.
import csv
import dataclasses
import math
import pathlib
import re
import typing
from dataclasses import dataclass, field

from adonis_drake.controllers.plan import shared_postures
from adonis_drake.controllers.registry import (
    CONTROLLERS,
    DEFAULT_CONTROLLER,
    ControllerEntry,
    controller,
    controller_of_config,
    plan_files,
)
from adonis_drake.controllers.servos import FOLLOW_RATIO, natural_frequency_hz
from adonis_drake.model import DEFAULT_TIME_STEP_S, JOINT_NAMES, PAPER_FIGURE3_PATH, REPO_ROOT, make_adonis_diagram
from adonis_drake.tasks import (
    DEFAULT_TASK_PATH,
    Task,
    TaskError,
    check_goals_outside_body,
    check_reachability,
    load_task,
    model_limits_deg,
)
from adonis_drake.tasks.yaml_loading import field_error, load_yaml_typed

SCENARIO_DIR = REPO_ROOT / "scenarios"

# The config of any registered controller; the YAML tag is the config's class name.
ControllerConfig = typing.Union[tuple(entry.config_type for entry in CONTROLLERS.values())]  # noqa: UP007


@dataclass
class PlantConfig:
    """The simulated plant."""

    time_step_s: float = DEFAULT_TIME_STEP_S  # discrete step of the MultibodyPlant, s
    # Choice: as in the paper ("no collision detection, with itself or its environment"), body parts
    # exert no contact forces on each other by default; clearance is measured on a plant of its own.
    self_contact: bool = False


@dataclass
class OutputConfig:
    """What a run writes besides its tables."""

    playback: bool = False  # also write a self-contained Meshcat playback HTML
    folder: str = ""  # the run folder when --out is not given ("": runs/<scenario file stem>)


@dataclass
class RunLimits:
    """Up-front bounds on what a run may ask for, checked before anything is built or simulated;
    raise them here or with the CLI's --max-simulated-s / --max-log-rows."""

    max_simulated_s: float = 300.0  # the longest a run may last (the Macarena takes 9-40 s), s
    max_log_rows: int = 500_000  # rows of log.parquet (one per plant step; ~0.3 kB each on disk)


TIMING_SOURCES = ("", "human")


@dataclass
class TimingConfig:
    """Where the subtasks' durations come from (the joint-torque controller's segment times; the
    force field's reach times follow them, `ForceFieldConfig.reach_times_from_dance`)."""

    # "": the dance file's; "human": the paper's human column (Figure 3, data/figure3_jerk.csv);
    # else a CSV file with columns subtask, duration_s.
    source: str = ""
    scale: float = 1.0  # every duration times this
    # Durations of single subtasks, s, by subtask id (as text, e.g. "6"), over the source's.
    durations_s: dict[str, float] = field(default_factory=dict)


@dataclass
class SearchParameter:
    """One parameter the search tunes: a float setting of the controller (`controller.<field>`) or
    `timing.scale`, within [low, high] (sampled on a log scale with `log`)."""

    name: str = ""
    low: float = float("nan")
    high: float = float("nan")
    log: bool = False


@dataclass
class SearchConfig:
    """What `adonis-drake optimize` tunes and minimises (app/optimize.py); empty parameters: no search."""

    parameters: list[SearchParameter] = field(default_factory=list)
    # "median_jerk_over_via_bound": the median over the subtasks of squared jerk over its via-point
    # bound; "total_jerk_over_via_bound": their sum.
    objective: str = "median_jerk_over_via_bound"
    duration_objective: bool = False  # the dance's duration as a second objective (a Pareto front)
    sampler: str = "cmaes"  # Optuna's "cmaes", "tpe" or "nsga2" (two objectives: nsga2 or tpe)
    subtasks: list[int] = field(default_factory=list)  # dance only these subtasks (a quick search); empty: all


@dataclass
class Scenario:
    """One run: what is danced, by which controller with which settings, on which plant."""

    dance_path: str = str(DEFAULT_TASK_PATH)  # the dance file (tasks/*.yaml)
    controller: ControllerConfig = field(default_factory=lambda: controller(DEFAULT_CONTROLLER).config_type())
    plant: PlantConfig = field(default_factory=PlantConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    limits: RunLimits = field(default_factory=RunLimits)
    timing: TimingConfig = field(default_factory=TimingConfig)
    # Dance only these subtasks of the dance file, in its order (empty: all); the first starts at rest.
    only_subtasks: list[int] = field(default_factory=list)
    search: SearchConfig = field(default_factory=SearchConfig)

    @property
    def entry(self) -> ControllerEntry:
        """The controller's registry entry."""
        return controller_of_config(self.controller)


def default_scenario_path(controller_name: str) -> pathlib.Path:
    """scenarios/macarena_<controller>.yaml: the standard run of a registered controller."""
    return SCENARIO_DIR / f"macarena_{controller(controller_name).stem}.yaml"


def paper_scenario_path(controller_name: str) -> pathlib.Path:
    """scenarios/paper_macarena_<controller>.yaml: the run on the paper's hand placements with the
    hand-made plan (the reproduction as the paper set it up)."""
    return SCENARIO_DIR / f"paper_macarena_{controller(controller_name).stem}.yaml"


def standard_runs() -> dict[str, tuple[str, pathlib.Path]]:
    """The runs `make run` makes, by label: each controller's default scenario (label: its name)
    and each of its variants (label <name>-<variant>, scenarios/macarena_<stem>_<variant>.yaml),
    as (controller name, scenario path)."""
    runs = {}
    for name, entry in CONTROLLERS.items():
        runs[name] = (name, default_scenario_path(name))
        for variant in entry.variants:
            runs[f"{name}-{variant.name}"] = (name, SCENARIO_DIR / f"macarena_{entry.stem}_{variant.name}.yaml")
    return runs


def touch_runs() -> dict[str, tuple[str, pathlib.Path]]:
    """The runs `make touch` makes, by label: each of the paper's controllers on the standard
    Macarena (label: its name) and on the touch Macarena (label <name>-touch,
    scenarios/touch_macarena_<stem>.yaml), as (controller name, scenario path)."""
    runs = {}
    for name, entry in CONTROLLERS.items():
        if entry.in_paper:
            runs[name] = (name, default_scenario_path(name))
            runs[f"{name}-touch"] = (name, SCENARIO_DIR / f"touch_macarena_{entry.stem}.yaml")
    return runs


def run_stem(label: str) -> str:
    """A standard run's label as a folder or file stem (force-field-orientation -> force_field_orientation)."""
    return label.replace("-", "_")


def scenario_for(controller_name: str, config: object | None = None) -> Scenario:
    """A scenario built in code: the Macarena by `controller_name` with `config` (default settings if None)."""
    entry = controller(controller_name)
    return Scenario(controller=config if config is not None else entry.config_type())


def _resolve_paths(node: object, folder: pathlib.Path) -> object:
    """A copy of a dataclass tree with every relative `*_path` string made absolute against `folder`."""
    changes = {}
    for f in dataclasses.fields(node):
        value = getattr(node, f.name)
        if dataclasses.is_dataclass(value):
            changes[f.name] = _resolve_paths(value, folder)
        elif f.name.endswith("_path") and isinstance(value, str) and value and not pathlib.Path(value).is_absolute():
            changes[f.name] = str((folder / value).resolve())
    return dataclasses.replace(node, **changes)


def dump_scenario(scenario: Scenario) -> str:
    """The scenario as YAML that `load_scenario` reads back. Drake writes the first of the controller
    types without its tag, which a scenario file must name (an untagged mapping is refused)."""
    from pydrake.common.yaml import yaml_dump_typed

    text = yaml_dump_typed(scenario, schema=Scenario)
    tag = f"!{type(scenario.controller).__name__}"
    untagged = re.compile(r"^controller:(?= \{|\n)", re.M)  # `controller:` then its mapping, no tag
    return untagged.sub(f"controller: {tag}", text, count=1)


def load_scenario(path: pathlib.Path | str) -> Scenario:
    """Loads a scenario file and resolves its relative paths (TaskError on a bad file)."""
    path = pathlib.Path(path)
    scenario = load_yaml_typed(path, Scenario)
    return _resolve_paths(scenario, path.resolve().parent)


def with_overrides(scenario: Scenario, *, controller_name: str | None = None,
                   dance_path: pathlib.Path | str | None = None, max_simulated_s: float | None = None,
                   max_log_rows: int | None = None) -> Scenario:
    """The scenario with the CLI's overrides: another controller (with its default settings, unless
    the scenario already names that controller), another dance file, other limits."""
    for name, value in (("max_simulated_s", max_simulated_s), ("max_log_rows", max_log_rows)):
        if value is not None:
            scenario = dataclasses.replace(scenario, limits=dataclasses.replace(scenario.limits, **{name: value}))
    if controller_name is not None and scenario.entry.name != controller_name:
        scenario = dataclasses.replace(scenario, controller=controller(controller_name).config_type())
    if dance_path is not None:
        scenario = dataclasses.replace(scenario, dance_path=str(pathlib.Path(dance_path)))
    return scenario


def check_limits(scenario: Scenario, duration_s: float, path: pathlib.Path | str | None = None) -> None:
    """TaskError unless a run of `duration_s` (simulated s) fits the scenario's limits."""
    limits = scenario.limits
    rows = duration_s / scenario.plant.time_step_s
    for name, value in (("max_simulated_s", limits.max_simulated_s), ("max_log_rows", limits.max_log_rows)):
        if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
                and value > 0):
            raise field_error(path, f"limits.{name}", f"expected a finite number > 0, got {value!r}")
    if duration_s > limits.max_simulated_s:
        raise field_error(path, "limits.max_simulated_s",
                          f"this run may last {duration_s:.4g} s of simulation; the limit is "
                          f"{limits.max_simulated_s:g} s: raise it with --max-simulated-s (or limits.max_simulated_s)")
    if rows > limits.max_log_rows:
        raise field_error(path, "limits.max_log_rows",
                          f"this run may log {rows:.4g} rows (~{rows * 0.3e-6:.3g} GB of log.parquet); the limit is "
                          f"{limits.max_log_rows} rows: raise it with --max-log-rows (or limits.max_log_rows)")


def check_step_durations(task: Task, scenario: Scenario) -> None:
    """TaskError naming the dance's step (its duration's field and line, its id) that is shorter
    than one plant step (it ran and diverged) or alone longer than the run may last (the limit's
    message then named only the scenario's limits)."""
    step, limit = scenario.plant.time_step_s, scenario.limits.max_simulated_s
    for k, s in enumerate(task.subtasks):
        where = f"{task.field_path(k)}.duration_s"
        if s.duration_s < step:
            raise field_error(scenario.dance_path, where, f"step {s.id} lasts {s.duration_s:g} s, less than one "
                              f"plant step ({step:g} s); expected a longer step")
        if s.duration_s > limit:
            raise field_error(scenario.dance_path, where, f"step {s.id} lasts {s.duration_s:g} s, longer than a run "
                              f"may last ({limit:g} s, the scenario's limits.max_simulated_s): shorten the step, "
                              f"or raise the limit with --max-simulated-s")


def selected(task: Task, scenario: Scenario, path=None) -> Task:
    """The dance with only the scenario's `only_subtasks` (all when empty)."""
    if not scenario.only_subtasks:
        return task
    ids = [s.id for s in task.subtasks]
    unknown = [k for k in scenario.only_subtasks if k not in ids]
    if unknown:
        raise field_error(path, "only_subtasks", f"no subtask {unknown} in the dance; it has {ids}")
    return dataclasses.replace(task, subtasks=[s for s in task.subtasks if s.id in scenario.only_subtasks])


def subtask_durations(timing: TimingConfig, path=None) -> dict[int, float] | None:
    """The durations a timing source gives, s by subtask id (None: the dance file's)."""
    if not timing.source:
        return None
    # The stdlib's csv, not pandas: a scenario loads at every start-up (docs/performance.md).
    if timing.source == "human":
        with PAPER_FIGURE3_PATH.open(newline="") as f:
            return {int(row["subtask"]): float(row["human_time_s"]) for row in csv.DictReader(f)}
    source = pathlib.Path(timing.source)
    expected = "expected 'human' or a CSV file with columns subtask, duration_s"
    try:
        with source.open(newline="") as f:
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError) as e:
        raise field_error(path, "timing.source", f"{expected}; {source}: {e}") from None
    durations = {}
    for line, row in enumerate(rows, start=2):  # line 1 is the header
        try:
            durations[int(row["subtask"])] = float(row["duration_s"])
        except (KeyError, ValueError, TypeError):
            cells = {k: row.get(k) for k in ("subtask", "duration_s")}
            shown = ", ".join(f"{k} {'empty' if not v else repr(v)}" for k, v in cells.items())
            raise field_error(path, "timing.source", f"{expected}; {source}, line {line}: {shown}") from None
    bad = {k: v for k, v in durations.items() if not (math.isfinite(v) and v > 0)}
    if bad:
        raise field_error(path, "timing.source", f"{source}: expected durations > 0 s, got {bad}")
    return durations


def retimed(task: Task, timing: TimingConfig, path=None) -> Task:
    """The dance with the timing's durations (a subtask the source does not name keeps its own; an
    oscillation always lasts its cycles), times `timing.scale`."""
    if not (isinstance(timing.scale, float) and math.isfinite(timing.scale) and timing.scale > 0):
        raise field_error(path, "timing.scale", f"expected a finite factor > 0, got {timing.scale!r}")
    durations = subtask_durations(timing, path) or {}
    ids = {str(s.id) for s in task.subtasks}
    for key, value in timing.durations_s.items():
        if key not in ids or not (isinstance(value, float) and math.isfinite(value) and value > 0):
            raise field_error(path, f"timing.durations_s.{key}",
                              f"expected a subtask id of the dance ({sorted(ids, key=int)}) with a duration > 0 s, "
                              f"got {value!r}")
        durations[int(key)] = value
    if not durations and timing.scale == 1.0:
        return task
    return dataclasses.replace(task, subtasks=[
        s if s.oscillation is not None else
        dataclasses.replace(s, duration_s=durations.get(s.id, s.duration_s) * timing.scale) for s in task.subtasks])


def check_oscillation_rates(task: Task, adonis, scenario: Scenario) -> None:
    """Every oscillation no faster than the joints it moves can follow under the scenario's
    controller: a servoed joint up to its servo's natural frequency / FOLLOW_RATIO, one without a
    servo up to what the controller says moves it (`ControllerEntry.unservoed_follow_hz`); TaskError
    naming the step, its line, the joint and the numbers otherwise."""
    entry = scenario.entry
    kp, _ = entry.servo_gains(scenario.controller).vectors()
    natural = natural_frequency_hz(adonis, kp)
    unservoed = entry.unservoed_follow_hz(scenario.controller)
    for k, s in enumerate(task.subtasks):
        if s.oscillation is None:
            continue
        for name in s.oscillation.amplitudes_deg:
            i = JOINT_NAMES.index(name)
            if kp[i] > 0:
                cap = natural[i] / FOLLOW_RATIO
                why = (f"its servo (kp {kp[i]:g} N m/rad) has a natural frequency of {natural[i]:.2f} Hz, and a PD "
                       f"follows a sinusoid only well below it (1/{FOLLOW_RATIO:g} of it)")
            else:
                cap = 0.0 if unservoed is None else unservoed / FOLLOW_RATIO
                why = ("it has no servo under this controller" if unservoed is None else
                       f"it has no servo under this controller, and what moves it follows the plan up to "
                       f"{unservoed:.2f} Hz (1/{FOLLOW_RATIO:g} of that)")
            if s.oscillation.frequency_hz > cap + 1e-9:
                raise TaskError(scenario.dance_path, task.where(k, goal=True),
                                f"frequency_hz: {s.oscillation.frequency_hz:g} Hz is faster than {name} follows under "
                                f"the {entry.name} controller (at most {cap:.2f} Hz): {why}")


def check_file_fields(scenario: Scenario, path: pathlib.Path | str | None = None) -> None:
    """TaskError naming the scenario's field (and its line) whose file is missing: the dance, and
    each data file the controller's settings name."""
    files = {"dance_path": scenario.dance_path,
             **{f"controller.{name}": value for name, value in plan_files(scenario.controller).items()}}
    for name, value in files.items():
        if not value:
            raise field_error(path, name, "empty; expected the path of a file")
        file = pathlib.Path(value)
        if not file.is_file():
            raise field_error(path, name, f"{file}: {'not a regular file' if file.exists() else 'no such file'}")


def validate_scenario(scenario: Scenario, path: pathlib.Path | str | None = None):
    """Checks every setting against the model before anything is built; returns the loaded dance.

    Raises TaskError naming the scenario file (or the dance or data file at fault), the field, its
    line and what was expected.
    """
    step = scenario.plant.time_step_s
    if not (isinstance(step, float) and math.isfinite(step) and 0 < step <= 0.01):
        raise field_error(path, "plant.time_step_s", f"expected a discrete step in (0, 0.01] s, got {step!r}")
    check_file_fields(scenario, path)
    diagram, adonis = make_adonis_diagram(time_step=step)
    task = retimed(selected(load_task(scenario.dance_path, limits_deg=model_limits_deg(adonis)), scenario, path),
                   scenario.timing, path)
    check_step_durations(task, scenario)
    touching = [k for k, s in enumerate(task.subtasks) if any(goal.touch for _, goal in s.hand_goals())]
    if touching and not scenario.plant.self_contact:
        raise field_error(path, "plant.self_contact", f"the dance touches ({task.where(touching[0], goal=True)} of "
                          f"{scenario.dance_path}): a touch needs the plant's self-contact (self_contact: true)")
    # The nominal length first; the built diagram's is checked too.
    check_limits(scenario, task.duration_s + scenario.entry.rest_s(scenario.controller), path)
    check_reachability(task, adonis, scenario.dance_path)
    check_goals_outside_body(task, diagram, adonis, scenario.dance_path)
    # The settings alone first (fast), then the plan (up to a minute), then the settings with the dance.
    for dance in (None, task):
        if dance is not None:
            check_oscillation_rates(task, adonis, scenario)
        if dance is not None and scenario.entry.reads_ik_plan(scenario.controller):
            shared_postures(task, scenario.dance_path)  # a goal no collision-free posture reaches fails here
        try:
            scenario.entry.validate(scenario.controller, adonis, dance)
        except TaskError as e:
            if e.path != "<data>":  # a data file the config names (postures, control points) is at fault
                raise
            raise field_error(path, f"controller.{e.field}", e.message) from None
    return task
