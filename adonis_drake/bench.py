"""`make bench`: how fast the dance runs, where the time goes, how it scales. Prints a table, writes bench.json.

Every figure is a ratio taken in one run: each controller's dance is interleaved with the plant
alone (same step, same state logging, no controller), the two advancing by turns 0.1 s of
simulated time at a time, so that machine noise hits both alike.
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
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from adonis_drake.diagrams import DEFAULT_SELF_CONTACT, make_macarena_diagram
from adonis_drake.io import environment_versions, write_text_atomic
from adonis_drake.model import NUM_DOF, add_adonis
from adonis_drake.plan import DEFAULT_POSTURES_PATH
from adonis_drake.simulate import run, run_end
from adonis_drake.tasks import DEFAULT_TASK_PATH, load_task


def plant_alone_diagram():
    """Adonis with zero actuation and the same state logging as the dances (the speed reference)."""
    builder = DiagramBuilder()
    adonis = add_adonis(builder, self_contact=DEFAULT_SELF_CONTACT)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(NUM_DOF)))
    builder.Connect(zero.get_output_port(), adonis.plant.get_actuation_input_port())
    LogVectorOutput(adonis.plant.get_state_output_port(), builder, publish_period=adonis.plant.time_step())
    return builder.Build()


def interleaved_walls(handles, chunk_s: float = 0.1) -> tuple[float, float, float]:
    """(controller wall s, plant-alone wall s, simulated s) of one full dance and the plant alone,
    advanced by turns `chunk_s` of simulated time at a time, so that both run through the same
    seconds of the machine (its speed swings by +-30% within a minute; whole runs one after the
    other put +-10% of noise into their ratio). The dance ends as in `simulate.run`: at its
    duration, or earlier when a feedback-timed controller reports its stop time.
    """
    dance, plant = Simulator(handles.diagram), Simulator(plant_alone_diagram())
    dance.Initialize()
    plant.Initialize()
    walls = [0.0, 0.0]
    t, end = 0.0, handles.duration_s
    while t < end - 1e-12:
        t = min(end, t + chunk_s)
        for i, simulator in enumerate((dance, plant)):
            start = time.perf_counter()
            simulator.AdvanceTo(t)
            walls[i] += time.perf_counter() - start
        end = run_end(handles, dance.get_context(), end)
    return walls[0], walls[1], t


def controller_rtf(controller: str, task=None, config=None) -> tuple[float, float]:
    """(real-time factor, simulated seconds) of one full dance (stepping only, no post-processing)."""
    handles = make_macarena_diagram(controller, task or load_task(), config)
    log = run(handles, progress=False)
    return log.real_time_factor, float(log.time_s[-1])


def _pool_job(_: int) -> float:
    return controller_rtf("joint-torque")[0]


def startup_s(repeats: int = 3) -> float:
    """Wall time of a fresh interpreter importing the package, loading the model and building a
    diagram (median of `repeats` interpreters: one start-up swings by +-20% with the machine)."""
    code = ("import time; t0 = time.perf_counter(); "
            "from adonis_drake.diagrams import make_macarena_diagram; from adonis_drake.tasks import load_task; "
            "make_macarena_diagram('joint-torque', load_task()); print(time.perf_counter() - t0)")
    times = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        times.append(float(out.stdout.strip().splitlines()[-1]))
    return statistics.median(times)


def force_field_us_per_step(sim_s: float = 3.0) -> float:
    """Microseconds per plant step spent in the force-field system's Python (its update and its
    force-list output; the other outputs are served from its state by C++).

    Measured by wrapping those two methods with a clock (about 0.2 us per call of overhead, far
    less than cProfile's), over `sim_s` of the dance after the lead-in.
    """
    from adonis_drake import force_field

    spent = [0.0]
    originals = {name: getattr(force_field.ForceFieldController, name) for name in ("_update", "_calc_forces")}

    def timed(method):
        def wrapper(self, *args):
            start = time.perf_counter()
            try:
                return method(self, *args)
            finally:
                spent[0] += time.perf_counter() - start
        return wrapper

    try:
        for name, method in originals.items():
            setattr(force_field.ForceFieldController, name, timed(method))
        handles = make_macarena_diagram("force-field", load_task())
        simulator = Simulator(handles.diagram)
        simulator.AdvanceTo(0.3)
        spent[0] = 0.0
        simulator.AdvanceTo(0.3 + sim_s)
    finally:
        for name, method in originals.items():
            setattr(force_field.ForceFieldController, name, method)
    return 1e6 * spent[0] / (sim_s / handles.adonis.plant.time_step())


def repeated_dance_files(times: int, folder: pathlib.Path) -> tuple[pathlib.Path, pathlib.Path]:
    """A dance file and a key-posture file with the Macarena repeated `times` times (ids renumbered)."""
    import yaml

    dance = yaml.safe_load(DEFAULT_TASK_PATH.read_text())
    postures = yaml.safe_load(DEFAULT_POSTURES_PATH.read_text())
    n = len(dance["subtasks"])
    dance["subtasks"] = [dict(s, id=s["id"] + r * n) for r in range(times) for s in dance["subtasks"]]
    postures["postures"] = [dict(p, subtask=p["subtask"] + r * n) for r in range(times) for p in postures["postures"]]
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
    from adonis_drake.joint_torque import JointTorqueConfig

    walls: dict[int, float] = {}
    simulated: dict[int, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        inputs = {times: repeated_dance_files(times, pathlib.Path(tmp)) for times in (1, 2, 4)}
        for _ in range(repeats):
            simulators = {}
            for times, (task_path, postures_path) in inputs.items():
                handles = make_macarena_diagram("joint-torque", load_task(task_path),
                                                JointTorqueConfig(postures_path=str(postures_path)))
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


def bench(runs: int = 5, pool_jobs: int = 4) -> dict:
    """Measures everything and returns the bench.json content."""
    plant, jt, ff, overhead, ff_ratio = [], [], [], [], []
    for _ in range(runs):
        jt_wall, plant_wall, simulated = interleaved_walls(make_macarena_diagram("joint-torque", load_task()))
        jt.append(simulated / jt_wall)
        plant.append(simulated / plant_wall)
        overhead.append(jt_wall / plant_wall)
        ff_wall, plant_wall, simulated = interleaved_walls(make_macarena_diagram("force-field", load_task()))
        ff.append(simulated / ff_wall)
        plant.append(simulated / plant_wall)
        ff_ratio.append(plant_wall / ff_wall)  # the force field's speed as a fraction of the plant's
    exponent, walls = growth_exponent()
    cores = os.cpu_count() or 1
    serial, pooled = pool_walls(pool_jobs, cores)

    def spread(values):
        return {"median": statistics.median(values), "min": min(values), "max": max(values)}

    return {
        "plant_only_rtf": statistics.median(plant),
        "joint_torque_rtf": statistics.median(jt),
        "force_field_rtf": statistics.median(ff),
        "joint_torque_overhead": statistics.median(overhead),
        "force_field_to_plant_rtf": statistics.median(ff_ratio),
        "startup_s": startup_s(),
        "force_field_us_per_step": force_field_us_per_step(),
        "growth_exponent": exponent,
        "pool_speedup": statistics.median(a / b for a, b in zip(serial, pooled, strict=True)),
        "cores": cores,
        "runs": runs,
        "spread": {"plant_only_rtf": spread(plant), "joint_torque_rtf": spread(jt), "force_field_rtf": spread(ff)},
        "growth_wall_s": {str(k): v for k, v in walls.items()},
        "pool": {"jobs": pool_jobs, "serial_s": serial, "pooled_s": pooled},
        "versions": environment_versions(),
    }


def format_table(result: dict) -> str:
    """The printed table: figure, value, target."""
    s = result["spread"]
    rows = [
        ("plant alone, real-time factor (median/min/max)",
         f"{result['plant_only_rtf']:.1f} ({s['plant_only_rtf']['min']:.1f}-{s['plant_only_rtf']['max']:.1f})", ""),
        ("joint-torque dance, real-time factor",
         f"{result['joint_torque_rtf']:.1f} ({s['joint_torque_rtf']['min']:.1f}-{s['joint_torque_rtf']['max']:.1f})",
         ""),
        ("joint-torque wall / plant-alone wall", f"{result['joint_torque_overhead']:.2f}", "<= 1.15"),
        ("force-field dance, real-time factor",
         f"{result['force_field_rtf']:.1f} ({s['force_field_rtf']['min']:.1f}-{s['force_field_rtf']['max']:.1f})",
         ">= 5"),
        ("force-field RTF / plant-alone RTF (machine-independent)", f"{result['force_field_to_plant_rtf']:.2f}", ""),
        ("start-up (import, model, diagram), s", f"{result['startup_s']:.2f}", "< 1.5"),
        ("force-field system, us per step (timed)", f"{result['force_field_us_per_step']:.0f}", "~100"),
        ("growth exponent, wall vs simulated time (dance x1, x2, x4)", f"{result['growth_exponent']:.2f}", "~1"),
        (f"process-pool speed-up ({result['pool']['jobs']} runs, {result['cores']} cores)",
         f"{result['pool_speedup']:.2f}", ">= 1.7"),
    ]
    width = max(len(r[0]) for r in rows)
    lines = [f"{'figure':<{width}}  {'value':>22}  target"]
    lines += [f"{a:<{width}}  {b:>22}  {c}" for a, b, c in rows]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="adonis-drake bench", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="interleaved runs per controller")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("bench.json"))
    args = parser.parse_args(argv)
    result = bench(runs=args.runs)
    print(format_table(result))
    write_text_atomic(args.out, json.dumps(result, indent=2, sort_keys=True) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
