"""The controller registry: everything that names a controller (CLI, scenarios, runs, diagrams,
golden tables, reproduce, bench) looks it up here. Adding a controller is one folder and one entry."""

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

from pydrake.systems.framework import DiagramBuilder

from adonis_drake.controllers import force_field, joint_torque, operational_space
from adonis_drake.controllers.ports import ControllerPorts
from adonis_drake.controllers.servos import PdGains
from adonis_drake.model import Adonis
from adonis_drake.tasks import Task


@dataclass(frozen=True)
class Variant:
    """A standard run of a controller besides its default: scenarios/macarena_<stem>_<name>.yaml."""

    name: str
    label: str  # its Figure 3 column's header
    description: str  # what it is, said under Figure 3


@dataclass(frozen=True)
class ControllerEntry:
    """One controller: its name, its config type, and how it adds itself to a diagram."""

    name: str  # as the CLI spells it, e.g. "joint-torque"
    config_type: type  # a dataclass with defaults; its class name is the scenario file's YAML tag
    add_to_builder: Callable[[DiagramBuilder, Adonis, Task, object], ControllerPorts]
    # Checks the config and the controller's plan against the dance; TaskError naming the field or plan file.
    validate: Callable[[object, Adonis, Task], None]
    description: str
    # Whether this config plans from the dance by IK (planning.ik_postures) rather than a plan file.
    reads_ik_plan: Callable[[object], bool] = lambda config: False
    # Standard runs besides the default one, each a scenario file macarena_<stem>_<variant>.yaml
    # (e.g. the force field's orientation mode); `make run` runs them all.
    variants: tuple[Variant, ...] = ()
    # The stem of its Figure 3 columns (ours_<stem>_jerk; a variant's: <stem>_<variant>): "torque"
    # and "force" are the paper's two controllers, on which its readings are checked.
    figure3_name: str = ""
    # The time at rest this config adds around the dance (before its first subtask, after its last), s.
    rest_s: Callable[[object], float] = lambda config: 0.0
    # The rate of a controller that updates slower than the plant steps (a reflex loop), Hz; None: every step.
    reflex_rate_hz: Callable[[object], float | None] = lambda config: None
    # The gains of the servos it drives the joints with: their kd is built into the plant as joint damping.
    servo_gains: Callable[[object], PdGains] = lambda config: PdGains()
    # How fast the joints it leaves without a servo (kp 0) follow a plan's oscillation, Hz (e.g. the
    # bandwidth of the fields that move them); None: they do not follow one.
    unservoed_follow_hz: Callable[[object], float | None] = lambda config: None
    # `make bench`'s targets for the dance's speed as a fraction of the plant alone's, by variant
    # ("" for the default run); a run without one is measured and printed, with no target.
    speed_targets: tuple[tuple[str, float], ...] = ()
    # Whether it is one of the paper's two controllers, with a paper scenario on the paper's hand
    # placements (scenarios/paper_macarena_<stem>.yaml) on which the paper's readings are checked.
    in_paper: bool = True

    @property
    def stem(self) -> str:
        """The name as a file or folder stem: run folders, golden tables, diagrams, scenarios."""
        return self.name.replace("-", "_")


CONTROLLERS: dict[str, ControllerEntry] = {entry.name: entry for entry in (
    ControllerEntry("joint-torque", joint_torque.JointTorqueConfig, joint_torque.add_joint_torque_controller,
                    joint_torque.validate, "joint-space PD torque control along splines through key postures",
                    reads_ik_plan=lambda config: not config.postures_path, figure3_name="torque",
                    variants=(Variant("human", "ours torque, human timing",
                                      "the joint-torque run with each subtask taking the paper's human time"),
                              Variant("optimised", "ours torque, optimised", "the joint-torque run with the "
                                      "settings the search found (scenarios/macarena_joint_torque_optimised.yaml)")),
                    rest_s=lambda config: config.lead_in_s + config.settle_s, speed_targets=(("", 0.8),),
                    servo_gains=lambda config: config.gains),
    ControllerEntry("force-field", force_field.ForceFieldConfig, force_field.add_force_field_controller,
                    force_field.validate, "convergent force fields at the hands, EPs through control points",
                    reads_ik_plan=force_field.reads_ik_plan, figure3_name="force",
                    variants=(Variant("orientation", "ours force + orientation", "the force field in orientation "
                                      "mode, with rotational fields at the palms (all twelve subtasks)"),
                              Variant("optimised", "ours force, optimised", "the force field with the settings "
                                      "the search found (scenarios/macarena_force_field_optimised.yaml)")),
                    rest_s=lambda config: config.lead_in_s + config.settle_s,
                    reflex_rate_hz=lambda config: config.field_rate_hz,
                    speed_targets=(("", 0.33), ("orientation", 0.3)),
                    servo_gains=lambda config: config.servo_gains_in_force(),
                    # The rhythm's tracking fields pull the palms and elbows back onto the plan's
                    # path at their final gain k (1/s): a first-order follower of bandwidth k / 2 pi.
                    unservoed_follow_hz=lambda config: config.final_gain_per_s / (2 * math.pi)),
    ControllerEntry("operational-space", operational_space.OperationalSpaceConfig,
                    operational_space.add_operational_space_controller, operational_space.validate,
                    "operational-space control of both palms' poses (Khatib), a posture servo in the null space",
                    reads_ik_plan=operational_space.reads_ik_plan, figure3_name="operational",
                    rest_s=lambda config: config.lead_in_s + config.settle_s,
                    reflex_rate_hz=lambda config: config.control_rate_hz, speed_targets=(("", 0.3),),
                    servo_gains=lambda config: config.servo_gains,
                    # The arms follow the plan's palms by the task's second-order law.
                    unservoed_follow_hz=lambda config: config.task_frequency_hz, in_paper=False),
)}
DEFAULT_CONTROLLER = "joint-torque"  # the controller of a scenario that names none
PAPER_CONTROLLERS = [name for name, entry in CONTROLLERS.items() if entry.in_paper]


def plan_files(config: object) -> dict[str, str]:
    """The data files a controller config names ({field: path}): every non-empty field called
    `*_path` (a posture file, a control-point file), which a run folder copies and hashes."""
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(config)
            if f.name.endswith("_path") and getattr(config, f.name)}


def controller(name: str) -> ControllerEntry:
    """The registry entry called `name`; ValueError listing the valid names otherwise."""
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; expected one of {list(CONTROLLERS)}")
    return CONTROLLERS[name]


def controller_of_config(config: object) -> ControllerEntry:
    """The registry entry whose config type `config` is."""
    for entry in CONTROLLERS.values():
        if type(config) is entry.config_type:
            return entry
    raise ValueError(f"{type(config).__name__} is not a registered controller config; "
                     f"expected one of {[e.config_type.__name__ for e in CONTROLLERS.values()]}")
