"""`make bench`: how fast the dance runs, where the time goes, how it scales. Prints a table, writes bench.json.

Every speed is taken as a ratio in one run: each standard dance (sim.scenario.standard_runs) is
interleaved with the plant alone (same step, same state logging, same monitor, no controller), the
two advancing by turns 0.1 s of simulated time at a time, so that machine noise hits both alike.
The history of these figures is in docs/performance.md.
"""

import argparse
import json
import math
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from adonis_drake.app.files import environment_versions, write_text_atomic
from adonis_drake.controllers.registry import CONTROLLERS, DEFAULT_CONTROLLER, controller
from adonis_drake.errors import AdonisError
from adonis_drake.model import NUM_DOF, add_adonis
from adonis_drake.planning.key_postures import DEFAULT_POSTURES_PATH
from adonis_drake.sim.diagrams import make_macarena_diagram
from adonis_drake.sim.scenario import (
    SCENARIO_DIR,
    Scenario,
    default_scenario_path,
    dump_scenario,
    load_scenario,
    run_stem,
    standard_runs,
)
from adonis_drake.sim.simulate import DiagramHandles, make_simulator, run
from adonis_drake.tasks import DEFAULT_TASK_PATH, load_task


def plant_alone_handles(scenario: Scenario) -> DiagramHandles:
    """Adonis with zero actuation, the same plant and state logging as the dances, no controller
    (the speed reference); it runs under the same monitor as every run."""
    builder = DiagramBuilder()
    adonis = add_adonis(builder, time_step=scenario.plant.time_step_s, self_contact=scenario.plant.self_contact)
    zero = builder.AddNamedSystem("zero_actuation", ConstantVectorSource(np.zeros(NUM_DOF)))
    builder.Connect(zero.get_output_port(), adonis.plant.get_actuation_input_port())
    logger = LogVectorOutput(adonis.plant.get_state_output_port(), builder, publish_period=adonis.plant.time_step())
    logger.set_name("state_logger")
    diagram = builder.Build()
    diagram.set_name("plant_alone")
    return DiagramHandles(diagram=diagram, adonis=adonis, state_logger=logger, controller="plant alone")


def interleaved_walls(handles: DiagramHandles, reference: DiagramHandles,
                      chunk_s: float = 0.1) -> tuple[float, float, float]:
    """(dance wall s, reference wall s, simulated s) of one full dance and the plant alone,
    advanced by turns `chunk_s` of simulated time at a time, so that both run through the same
    seconds of the machine (its speed swings by +-30% within a minute). The dance ends as in
    `simulate.run`: at its duration, or when its monitor reports the controller's stop time."""
    dance, _ = make_simulator(handles)
    plant, _ = make_simulator(reference)
    walls = [0.0, 0.0]
    t, end = 0.0, handles.duration_s
    while t < end - 1e-12:
        target = min(end, t + chunk_s)
        start = time.perf_counter()
        status = dance.AdvanceTo(target)
        walls[0] += time.perf_counter() - start
        t = dance.get_context().get_time()
        if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
            end = t
        start = time.perf_counter()
        plant.AdvanceTo(t)
        walls[1] += time.perf_counter() - start
    return walls[0], walls[1], t


def default_handles(controller_name: str) -> DiagramHandles:
    """The diagram of a controller's default scenario."""
    return make_macarena_diagram(load_scenario(default_scenario_path(controller_name)))


def controller_rtf(controller_name: str) -> tuple[float, float]:
    """(real-time factor, simulated seconds) of one full dance (stepping only, no post-processing)."""
    log = run(default_handles(controller_name), progress=False)
    return log.real_time_factor, float(log.time_s[-1])


def _pool_job(_: int) -> float:
    return controller_rtf(DEFAULT_CONTROLLER)[0]


def startup_s(repeats: int = 3) -> float:
    """Wall time of a fresh interpreter importing the package, loading the model and building the
    joint-torque diagram from its scenario (median of `repeats` interpreters: one start-up swings by
    +-20% with the machine)."""
    code = ("import time; t0 = time.perf_counter(); "
            "from adonis_drake.app.bench import default_handles; default_handles('joint-torque'); "
            "print(time.perf_counter() - t0)")
    times = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        times.append(float(out.stdout.strip().splitlines()[-1]))
    return statistics.median(times)


def repeated_dance_files(times: int, folder: pathlib.Path) -> tuple[pathlib.Path, pathlib.Path]:
    """A dance file and a key-posture file with the Macarena repeated `times` times (ids renumbered)."""
    import copy

    import yaml

    dance = yaml.safe_load(DEFAULT_TASK_PATH.read_text())
    postures = yaml.safe_load(DEFAULT_POSTURES_PATH.read_text())
    n = len(dance["subtasks"])
    # Deep copies: shared objects would be written as YAML aliases, which the loader refuses.
    dance["subtasks"] = [dict(copy.deepcopy(s), id=s["id"] + r * n) for r in range(times) for s in dance["subtasks"]]
    postures["postures"] = [dict(copy.deepcopy(p), subtask=p["subtask"] + r * n)
                            for r in range(times) for p in postures["postures"]]
    task_path, postures_path = folder / f"dance_x{times}.yaml", folder / f"postures_x{times}.yaml"
    task_path.write_text(yaml.safe_dump(dance))
    postures_path.write_text(yaml.safe_dump(postures))
    return task_path, postures_path


def growth_exponent(rounds: int = 100, repeats: int = 2) -> tuple[float, dict[int, float]]:
    """Wall time of the joint-torque dance repeated 1, 2, 4 times, and the exponent of its growth
    with the simulated time (the dance x4 is 32.9 s, not 4 x 8.8 s: one lead-in and one settle).

    The three dances advance in lock-step, each by 1/`rounds` of its length per round, so all three
    run through the same seconds of the machine and end together (one after the other, runs of
    0.7-3 s swung the exponent between 0.82 and 1.12 with the machine's drift). Each size keeps the
    smaller of `repeats` such passes.
    """
    from adonis_drake.controllers.joint_torque import JointTorqueConfig

    walls: dict[int, float] = {}
    simulated: dict[int, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        inputs = {times: repeated_dance_files(times, pathlib.Path(tmp)) for times in (1, 2, 4)}
        for _ in range(repeats):
            simulators = {}
            for times, (task_path, postures_path) in inputs.items():
                scenario = Scenario(controller=JointTorqueConfig(postures_path=str(postures_path)))
                handles = make_macarena_diagram(scenario, load_task(task_path))
                simulators[times] = Simulator(handles.diagram)
                simulators[times].Initialize()
                simulated[times] = handles.duration_s
            spent = dict.fromkeys(simulators, 0.0)
            for r in range(1, rounds + 1):
                for times, simulator in simulators.items():
                    start = time.perf_counter()
                    simulator.AdvanceTo(simulated[times] * r / rounds)
                    spent[times] += time.perf_counter() - start
            for times, wall in spent.items():
                walls[times] = min(walls.get(times, math.inf), wall)
    x = np.log([simulated[k] for k in walls])
    y = np.log(list(walls.values()))
    return float(np.polyfit(x, y, 1)[0]), walls


def pool_walls(jobs: int, cores: int, rounds: int = 3) -> tuple[list[float], list[float]]:
    """Wall times of `jobs` joint-torque dances in this process and on a pool of `cores` processes,
    alternating, `rounds` times (the speed-up is the median of the rounds' ratios: on this VM the
    second core is now and then taken by the host for seconds, which one round alone reads as a
    speed-up of 1.3)."""
    serial, pooled = [], []
    with ProcessPoolExecutor(max_workers=cores) as pool:
        list(pool.map(_pool_job, range(cores)))  # the workers' start-up (imports) is not the runs'
        for _ in range(rounds):
            start = time.perf_counter()
            for k in range(jobs):
                _pool_job(k)
            serial.append(time.perf_counter() - start)
            start = time.perf_counter()
            list(pool.map(_pool_job, range(jobs)))
            pooled.append(time.perf_counter() - start)
    return serial, pooled


def sweep_rates(trials_per_worker: int = 3) -> dict[int, float]:
    """Simulations per minute of the search's trial function (the joint-torque standard dance with
    its evaluation, from a plain scenario text) on Dask LocalClusters of 1 and 2 single-threaded
    worker processes, one cluster after the other in this run; each worker first runs one trial
    unmeasured (its imports and the plan's cache)."""
    from distributed import wait

    from adonis_drake.app.optimize import run_trial, search_client

    text = dump_scenario(load_scenario(default_scenario_path(DEFAULT_CONTROLLER)))
    rates = {}
    for workers in (1, 2):
        client = search_client(None, workers)  # the search's own cluster: on loopback only
        try:
            wait([client.submit(run_trial, text, {}, pure=False) for _ in range(workers)])
            jobs = workers * trials_per_worker
            start = time.perf_counter()
            wait([client.submit(run_trial, text, {}, pure=False) for _ in range(jobs)])
            rates[workers] = 60.0 * jobs / (time.perf_counter() - start)
        finally:
            client.close()
            client.cluster.close()
    return rates


def bench(runs: int = 5, pool_jobs: int = 4) -> dict:
    """Measures everything and returns the bench.json content."""
    standard = {run_stem(label): path for label, (_, path) in standard_runs().items()}
    standard.update(touch_runs())  # the touch Macarena, with self-contact (its plant alone has contact too)
    rtf: dict[str, list[float]] = {"plant_only": [], **{stem: [] for stem in standard}}
    to_plant: dict[str, list[float]] = {stem: [] for stem in standard}
    for _ in range(runs):
        for stem, path in standard.items():
            scenario = load_scenario(path)
            dance_wall, plant_wall, simulated = interleaved_walls(make_macarena_diagram(scenario),
                                                                  plant_alone_handles(scenario))
            rtf[stem].append(simulated / dance_wall)
            rtf["plant_only"].append(simulated / plant_wall)
            to_plant[stem].append(plant_wall / dance_wall)  # the dance's speed as a fraction of the plant's
    exponent, walls = growth_exponent()
    cores = os.cpu_count() or 1
    serial, pooled = pool_walls(pool_jobs, cores)
    rates = {f"{entry.stem}_rate_hz": entry.reflex_rate_hz(load_scenario(default_scenario_path(name)).controller)
             for name, entry in CONTROLLERS.items()}
    sweep = sweep_rates()

    def spread(values):
        return {"median": statistics.median(values), "min": min(values), "max": max(values)}

    result = {f"{key}_rtf": statistics.median(values) for key, values in rtf.items()}
    result.update({f"{key}_to_plant_rtf": statistics.median(values) for key, values in to_plant.items()})
    result.update({k: v for k, v in rates.items() if v is not None})
    result.update({
        # Each standard run's controller and speed target (a fraction of the plant alone's), for the table.
        "standard_runs": standard_run_targets(),
        "touch_runs": list(touch_runs()),
        "startup_s": startup_s(),
        "growth_exponent": exponent,
        "pool_speedup": statistics.median(a / b for a, b in zip(serial, pooled, strict=True)),
        "sweep_sims_per_min_1w": sweep[1],
        "sweep_sims_per_min_2w": sweep[2],
        "sweep_efficiency": sweep[2] / (2 * sweep[1]),
        "cores": cores,
        "runs": runs,
        "spread": {f"{key}_rtf": spread(values) for key, values in rtf.items()},
        "growth_wall_s": {str(k): v for k, v in walls.items()},
        "pool": {"jobs": pool_jobs, "serial_s": serial, "pooled_s": pooled},
        "versions": environment_versions(),
    })
    return result


def touch_runs() -> dict[str, pathlib.Path]:
    """{stem: scenario} of the touch Macarena's runs (scenarios/touch_macarena_<controller>.yaml)."""
    return {path.stem: path for path in sorted(SCENARIO_DIR.glob("touch_macarena_*.yaml"))}


def standard_run_targets() -> dict[str, dict]:
    """{run stem: {"controller": its controller's stem, "target": its speed target or None}} of
    every standard run, from the registry."""
    out = {}
    for label, (name, _) in standard_runs().items():
        entry = controller(name)
        variant = label.removeprefix(name).removeprefix("-")
        out[run_stem(label)] = {"controller": entry.stem, "target": dict(entry.speed_targets).get(variant)}
    return out


def format_table(result: dict) -> str:
    """The printed table: figure, value, target."""
    s = result["spread"]

    def with_spread(key):
        return f"{result[key]:.1f} ({s[key]['min']:.1f}-{s[key]['max']:.1f})"

    rows = [("plant alone, real-time factor (median, min-max)", with_spread("plant_only_rtf"), "")]
    for stem, standard in result["standard_runs"].items():
        rate = result.get(f"{standard['controller']}_rate_hz")
        at = f" (at {rate:g} Hz)" if rate is not None else ""
        rows.append((f"{stem} dance, real-time factor{at}", with_spread(f"{stem}_rtf"), ""))
        rows.append((f"{stem} RTF / plant-alone RTF (interleaved)", f"{result[f'{stem}_to_plant_rtf']:.2f}",
                     f">= {standard['target']:g}" if standard["target"] is not None else ""))
    for stem in result.get("touch_runs", []):  # beside the same controller's Macarena without contact
        rows.append((f"{stem} dance, real-time factor (self-contact on)", with_spread(f"{stem}_rtf"), ""))
        rows.append((f"{stem} RTF / plant-alone RTF (both with self-contact)", f"{result[f'{stem}_to_plant_rtf']:.2f}",
                     ""))
    rows += [
        ("start-up (import, model, diagram), s", f"{result['startup_s']:.2f}", "<= 1"),
        ("growth exponent, wall vs simulated time (dance x1, x2, x4)", f"{result['growth_exponent']:.2f}", "~1"),
        (f"process-pool speed-up ({result['pool']['jobs']} runs, {result['cores']} cores)",
         f"{result['pool_speedup']:.2f}", ">= 1.7"),
        ("search trials on Dask, 1 worker, per minute", f"{result['sweep_sims_per_min_1w']:.1f}", ""),
        ("search trials on Dask, 2 workers, per minute", f"{result['sweep_sims_per_min_2w']:.1f}", ""),
        ("sweep efficiency (2 workers / twice 1 worker)", f"{result['sweep_efficiency']:.2f}", ">= 0.85"),
    ]
    width = max(len(r[0]) for r in rows)
    lines = [f"{'figure':<{width}}  {'value':>22}  target"]
    lines += [f"{a:<{width}}  {b:>22}  {c}" for a, b, c in rows]
    return "\n".join(lines)


def check_writable(path: pathlib.Path) -> None:
    """AdonisError unless a file can be written at `path` (tried with a temporary file beside it)."""
    if path.is_dir():
        raise AdonisError(f"bench --out {path}: is a folder; expected a file name such as bench.json")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path.parent, prefix=f".{path.name}.", suffix=".probe"):
            pass
    except OSError as e:
        raise AdonisError(f"bench --out {path}: cannot write there ({e.strerror}); choose another file") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="adonis-drake bench", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="interleaved runs per controller")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("bench.json"))
    args = parser.parse_args(argv)
    if args.runs < 1:
        raise AdonisError(f"bench --runs: expected at least 1 interleaved run, got {args.runs}")
    check_writable(args.out)  # before the bench's minutes, not after
    result = bench(runs=args.runs)
    print(format_table(result))
    write_text_atomic(args.out, json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
