"""`make plans` (`adonis-drake plans`): plan every committed scenario and dance, and ship the plans.

Every scenario in scenarios/, and every other dance in tasks/ under each controller's standard
scenario, is validated and its diagram built, which is what asks for its plans (the IK postures of
its dance; the palms' paths of a `path: cartesian` run). The plans used are copied into data/plans/
and the files there that nothing committed uses are removed, so a fresh clone plans nothing and
every machine runs the same plan bits. `--check` plans nothing: it names every committed scenario or
dance whose plan is not shipped (a stale plan), with the command that refreshes them.
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import sys

from adonis_drake.controllers.registry import CONTROLLERS, plan_files
from adonis_drake.errors import AdonisError
from adonis_drake.model import REPO_ROOT
from adonis_drake.planning import plan_store
from adonis_drake.sim.scenario import SCENARIO_DIR, default_scenario_path, load_scenario, with_overrides

TASK_DIR = REPO_ROOT / "tasks"


def committed_runs() -> list[tuple[str, object]]:
    """(what, scenario) of every committed scenario, and of every other dance in tasks/ (one that no
    scenario dances, e.g. the tutorial's) under each controller's standard scenario. The files in
    tasks/ that a scenario names as data (postures, control points) are not dances."""
    scenarios = {p: load_scenario(p) for p in sorted(SCENARIO_DIR.glob("*.yaml"))}
    named = set()
    for scenario in scenarios.values():
        named.add(pathlib.Path(scenario.dance_path).resolve())
        named |= {pathlib.Path(path).resolve() for path in plan_files(scenario.controller).values()}
    runs = [(str(p.relative_to(REPO_ROOT)), scenario) for p, scenario in scenarios.items()]
    for dance in sorted(TASK_DIR.glob("*.yaml")):
        if dance.resolve() in named:
            continue
        for name in CONTROLLERS:
            standard = default_scenario_path(name)
            runs.append((f"{dance.relative_to(REPO_ROOT)} under {standard.relative_to(REPO_ROOT)}",
                         with_overrides(load_scenario(standard), dance_path=dance)))
    return runs


def build_plans(what: str, scenario) -> None:
    """Asks for every plan a run of `scenario` reads: validation, then the diagram's build."""
    from adonis_drake.sim.diagrams import make_macarena_diagram
    from adonis_drake.sim.scenario import validate_scenario

    task = validate_scenario(scenario, what)
    make_macarena_diagram(scenario, task)


def stale_plans() -> list[str]:
    """What committed runs read a plan that is not shipped (planning nothing): one line each."""
    stale = []
    with plan_store.shipped_only():
        for what, scenario in committed_runs():
            try:
                build_plans(what, scenario)
            except plan_store.PlanNotShippedError as e:
                stale.append(f"{what}: {e}")
    return stale


def write_shipped_plans() -> tuple[list[pathlib.Path], list[pathlib.Path]]:
    """Plans every committed run (from the cache where it has the plan) and makes data/plans/ hold
    exactly the plans they use; returns (files written, files removed)."""
    plan_store.used.clear()
    for what, scenario in committed_runs():
        print(f"plans of {what}", file=sys.stderr, flush=True)
        build_plans(what, scenario)
    keep, written = set(), []
    for kind, key in sorted(plan_store.used):
        source = plan_store.source_file(kind, key)
        target = plan_store.plan_path(plan_store.SHIPPED_DIR, kind, key)
        keep.add(target)
        if source is None:  # planned but not cached
            raise AdonisError(f"the {kind} plan {key} was planned without a cache; nothing to ship")
        if source != target:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)
            written.append(target)
    removed = [p for p in plan_store.SHIPPED_DIR.glob("*/*.npz") if p not in keep]
    for p in removed:
        p.unlink()
    return written, removed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="adonis-drake plans", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="plan nothing; list the committed runs whose plan "
                        "is not shipped (exit 1 if any)")
    args = parser.parse_args(argv)
    if args.check:
        stale = stale_plans()
        for line in stale:
            print(line)
        print(f"{len(stale)} committed run(s) read a plan that is not shipped"
              + (f"; run `{plan_store.REFRESH_COMMAND}` and commit data/plans/" if stale else ""))
        return 1 if stale else 0
    written, removed = write_shipped_plans()
    for p in written:
        print(f"wrote {p.relative_to(REPO_ROOT)}")
    for p in removed:
        print(f"removed {p.relative_to(REPO_ROOT)} (no committed run reads it)")
    shipped = sorted(plan_store.SHIPPED_DIR.glob("*/*.npz"))
    print(f"data/plans/: {len(shipped)} plans, {sum(p.stat().st_size for p in shipped) / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
