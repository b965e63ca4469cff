"""The search block of a scenario: which parameters a search may tune, their current values, a
scenario with them set, and the checks run before any trial (`optimize`)."""

import dataclasses
import math

from adonis_drake.errors import AdonisError
from adonis_drake.sim.scenario import Scenario, SearchConfig
from adonis_drake.tasks.yaml_loading import field_error

OBJECTIVES = ("median_jerk_over_via_bound", "total_jerk_over_via_bound")
SAMPLERS = ("cmaes", "tpe", "nsga2")
DURATION_PREFIX = "timing.durations_s."


def parameter_value(scenario: Scenario, name: str, task=None) -> float:
    """The scenario's current value of a search parameter (a subtask's duration: the dance's, from
    `task`, unless the scenario's timing names it)."""
    if name.startswith(DURATION_PREFIX):
        key = name[len(DURATION_PREFIX):]
        return float(scenario.timing.durations_s.get(key, task.subtask(int(key)).duration_s if task else float("nan")))
    section, _, field_name = name.partition(".")
    return float(getattr(getattr(scenario, section), field_name))


def with_parameters(scenario: Scenario, values: dict[str, float]) -> Scenario:
    """The scenario with the search parameters set (`controller.<field>`, `timing.scale`,
    `timing.durations_s.<subtask id>`)."""
    for name, value in values.items():
        if name.startswith(DURATION_PREFIX):
            durations = {**scenario.timing.durations_s, name[len(DURATION_PREFIX):]: float(value)}
            scenario = dataclasses.replace(scenario, timing=dataclasses.replace(scenario.timing, durations_s=durations))
            continue
        section, _, field_name = name.partition(".")
        part = dataclasses.replace(getattr(scenario, section), **{field_name: float(value)})
        scenario = dataclasses.replace(scenario, **{section: part})
    return scenario


def check_search(scenario: Scenario, path, budget: int) -> SearchConfig:
    """The search block and the budget, checked before any trial: known float parameters, bounds
    low < high that the controller accepts (its validation at both bounds), a known objective and
    sampler, a budget >= 1."""
    search = scenario.search
    if not isinstance(budget, int) or budget < 1:
        raise field_error(path, "--budget", f"expected a whole number of trials >= 1, got {budget!r}")
    if not search.parameters:
        raise field_error(path, "search.parameters", "expected at least one parameter to tune "
                          "(name: controller.<field> or timing.scale, low, high)")
    if search.objective not in OBJECTIVES:
        raise field_error(path, "search.objective", f"unknown objective {search.objective!r}; expected one of "
                          f"{list(OBJECTIVES)}")
    if search.sampler not in SAMPLERS:
        raise field_error(path, "search.sampler",
                          f"unknown sampler {search.sampler!r}; expected one of {list(SAMPLERS)}")
    if search.duration_objective and search.sampler == "cmaes":
        raise field_error(path, "search.sampler", "CMA-ES minimises one objective; with duration_objective use "
                          "nsga2 or tpe")
    config_fields = {f.name: f for f in dataclasses.fields(scenario.controller)}
    for k, p in enumerate(search.parameters):
        where = f"search.parameters[{k}]"
        section, _, field_name = p.name.partition(".")
        known = ((section == "controller" and field_name in config_fields
                  and isinstance(getattr(scenario.controller, field_name), float)) or p.name == "timing.scale"
                 or (p.name.startswith(DURATION_PREFIX) and p.name[len(DURATION_PREFIX):].isdigit()))
        if not known:
            floats = [f"controller.{n}" for n in config_fields if isinstance(getattr(scenario.controller, n), float)]
            raise field_error(path, f"{where}.name", f"unknown parameter {p.name!r}; expected timing.scale, "
                              f"{DURATION_PREFIX}<subtask id> or a float setting of "
                              f"{type(scenario.controller).__name__}: {floats}")
        if not (math.isfinite(p.low) and math.isfinite(p.high) and p.low < p.high) or (p.log and p.low <= 0):
            log = " > 0 (log)" if p.log else ""
            raise field_error(path, f"{where}.low",
                              f"expected finite bounds low < high{log}, got [{p.low!r}, {p.high!r}]")
        for bound in (p.low, p.high):
            try:
                trial = with_parameters(scenario, {p.name: bound})
                if section == "controller":
                    trial.controller.validate()
                elif not bound > 0:
                    raise field_error(path, p.name, "expected a value > 0")
            except AdonisError as e:
                raise field_error(path, f"{where}.{'low' if bound == p.low else 'high'}",
                                  f"{bound!r} is outside what the controller accepts: {e}") from None
    return search


