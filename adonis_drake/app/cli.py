"""The `adonis-drake` command: model | hold | run | evaluate | export | diagram | reproduce | optimize | plans |
bench."""

from __future__ import annotations

import argparse
import math
import pathlib
import sys

import numpy as np

from adonis_drake.controllers.registry import CONTROLLERS
from adonis_drake.errors import AdonisError, interrupt_message
from adonis_drake.sim.scenario import RunLimits


class UsageError(AdonisError):
    """The command line is incomplete or a value is out of range (exit 2 with the message)."""


def _cmd_model(args: argparse.Namespace) -> int:
    from adonis_drake.model import make_adonis_diagram, summary_table

    _, adonis = make_adonis_diagram()
    print(summary_table(adonis))
    return 0


def _cmd_hold(args: argparse.Namespace) -> int:
    from adonis_drake.app.files import LOG_NAME, provenance, write_log_atomic, write_text_atomic
    from adonis_drake.app.run_folder import StagedRunFolder, update_manifest
    from adonis_drake.sim.diagrams import make_hold_diagram
    from adonis_drake.sim.playback import playback_html
    from adonis_drake.sim.simulate import KeyboardInterruptWithLog, run

    if not (math.isfinite(args.max_simulated_s) and args.max_simulated_s > 0):
        raise UsageError(f"hold --max-simulated-s: expected a finite number > 0, got {args.max_simulated_s!r}")
    if not (math.isfinite(args.duration) and 0 < args.duration <= args.max_simulated_s):
        raise UsageError(f"hold --duration: expected a finite time in (0, {args.max_simulated_s:g}] s, got "
                         f"{args.duration!r} (--max-simulated-s raises the limit)")
    handles = make_hold_diagram(duration_s=args.duration)
    with StagedRunFolder(args.out, force=args.force) as staging:
        out = staging.path
        update_manifest(out, **provenance(), controller="hold", config={"duration_s": args.duration})
        try:
            log = run(handles)
        except KeyboardInterruptWithLog as e:
            write_log_atomic(out / LOG_NAME, e.log.to_frame())
            raise
        frame = log.to_frame()
        write_log_atomic(out / LOG_NAME, frame)
        html = write_text_atomic(out / "playback_hold.html", playback_html({"hold": frame}))
        drift_deg = float(np.degrees(np.max(np.abs(log.q))))
        summary = (f"neutral hold under gravity-compensated PD: {args.duration:g} s simulated in "
                   f"{log.wall_time_s:.2f} s wall (real-time factor {log.real_time_factor:.1f}); "
                   f"largest joint drift {drift_deg:.3g} deg; playback {staging.target / html.name}\n")
        write_text_atomic(out / "summary.txt", summary)
        update_manifest(out, log_rows=len(log.time_s), simulated_s=float(log.time_s[-1]))
    print(summary, end="")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    import dataclasses

    from adonis_drake.app.runs import run_scenario
    from adonis_drake.evaluation.body import body_problems
    from adonis_drake.sim.scenario import default_scenario_path, load_scenario, with_overrides

    if args.scenario is None and args.controller is None:
        raise UsageError("run needs a scenario file or --controller (e.g. adonis-drake run "
                         "scenarios/macarena_force_field.yaml)")
    for flag, value in (("--max-simulated-s", args.max_simulated_s), ("--max-log-rows", args.max_log_rows)):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise UsageError(f"run {flag}: expected a finite number > 0, got {value!r}")
    path = args.scenario if args.scenario is not None else default_scenario_path(args.controller)
    scenario = with_overrides(load_scenario(path), controller_name=args.controller, dance_path=args.task,
                              max_simulated_s=args.max_simulated_s, max_log_rows=args.max_log_rows)
    if args.playback:
        scenario = dataclasses.replace(scenario, output=dataclasses.replace(scenario.output, playback=True))
    out = args.out or (pathlib.Path(scenario.output.folder) if scenario.output.folder
                       else pathlib.Path("runs") / pathlib.Path(path).stem)
    result = run_scenario(scenario, scenario_path=path, out=out, force=args.force)
    print((result.out / "summary.txt").read_text(), end="")
    print(f"run folder: {result.out}")
    if args.filmstrip:
        from adonis_drake.app.reevaluate import write_run_filmstrip

        print(f"wrote {write_run_filmstrip(result.out)}")
    return 1 if args.strict and body_problems(result.subtasks) else 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from adonis_drake.app.reevaluate import evaluate_run_folder

    result = evaluate_run_folder(args.folder, partial=args.partial, force=args.force)
    print(result.evaluation.to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    for note in result.notes:
        print(f"note: {note}")
    print("wrote " + " and ".join(str(p) for p in result.written))
    return 1 if result.differs else 0


def _cmd_filmstrip(args: argparse.Namespace) -> int:
    from adonis_drake.app.reevaluate import write_run_filmstrip

    print(f"wrote {write_run_filmstrip(args.folder, args.out)}")
    return 0


def _cmd_video(args: argparse.Namespace) -> int:
    from adonis_drake.app.reevaluate import write_runs_video

    frames = write_runs_video(args.folders, args.out, fps=args.fps)
    print(f"wrote {args.out} ({frames} frames at {args.fps or 30:g} fps)")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from adonis_drake.app.files import export_log_csv

    for path in export_log_csv(args.folder):
        print(f"wrote {path}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from adonis_drake.app.reproduce import reproduce

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"reproduce --jobs: expected at least 1, got {args.jobs}")
    out = args.out or pathlib.Path("results/touch" if args.touch else "results/latest")
    result = reproduce(out, force=args.force, playback=not args.no_playback, jobs=args.jobs, rerun=args.rerun,
                       touch=args.touch)
    print((result.out / "summary.txt").read_text(), end="")
    print(f"reproduction folder: {result.out}")
    return 0


def _cmd_optimize(args: argparse.Namespace) -> int:
    from adonis_drake.app.optimize import optimize

    result = optimize(args.scenario, budget=args.budget, out=args.out, workers=args.workers, scheduler=args.scheduler,
                      seed=args.seed, resume=args.resume)
    print((result.out / "search.txt").read_text(), end="")
    print(f"search folder: {result.out} (best_scenario.yaml, trials.csv, convergence.png)")
    return 0


def _cmd_diagram(args: argparse.Namespace) -> int:
    from adonis_drake.app.diagram_files import write_diagrams

    for path in write_diagrams(args.out, svg=not args.dot_only):
        print(f"wrote {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `adonis-drake` console script."""
    parser = argparse.ArgumentParser(prog="adonis-drake", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("model", help="print the model's links, masses, inertias and joints")
    p.set_defaults(func=_cmd_model)
    p = sub.add_parser("hold", help="simulate the neutral posture held by gravity-compensated PD")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results/hold"))
    p.add_argument("--duration", type=float, default=2.0, help="simulated seconds")
    p.add_argument("--max-simulated-s", type=float, default=RunLimits.max_simulated_s,
                   help="refuse a longer --duration (default %(default)g s)")
    p.add_argument("--force", action="store_true", help="replace an existing run folder once the new one is complete")
    p.set_defaults(func=_cmd_hold)
    p = sub.add_parser("run", help="simulate one scenario (a dance by one controller) and write a run folder")
    p.add_argument("scenario", type=pathlib.Path, nargs="?", default=None,
                   help="scenario file (default: scenarios/macarena_<controller>.yaml)")
    p.add_argument("--controller", choices=list(CONTROLLERS), default=None,
                   help="run this controller (its default settings unless the scenario names it): "
                   + "; ".join(f"{e.name}: {e.description}" for e in CONTROLLERS.values()))
    p.add_argument("--out", type=pathlib.Path, default=None,
                   help="run folder to create (default: the scenario's output.folder, else runs/<scenario>)")
    p.add_argument("--task", type=pathlib.Path, default=None, help="dance file, overriding the scenario's")
    p.add_argument("--force", action="store_true", help="replace an existing run folder once the new one is complete")
    p.add_argument("--playback", action="store_true", help="also write a Meshcat playback HTML")
    p.add_argument("--filmstrip", action="store_true",
                   help="also draw the run's filmstrip (DIR/filmstrip.png; `adonis-drake filmstrip DIR` later)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 when two body parts went into each other or a joint was driven into its limit "
                   "(the run folder is written either way)")
    p.add_argument("--max-simulated-s", type=float, default=None,
                   help="refuse a run that may last longer, s (default: the scenario's limits.max_simulated_s, "
                   f"{RunLimits.max_simulated_s:g})")
    p.add_argument("--max-log-rows", type=int, default=None,
                   help="refuse a run that may log more rows (default: the scenario's limits.max_log_rows, "
                   f"{RunLimits.max_log_rows})")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("bench", help="benchmark the dances (prints a table, writes bench.json)", add_help=False)
    p.set_defaults(func=None)
    p = sub.add_parser("plans", help="plan every committed scenario and dance into data/plans/ (--check: list "
                       "stale ones)", add_help=False)
    p.set_defaults(func=None)
    p = sub.add_parser("evaluate", help="recompute a run folder's tables from its saved log and inputs "
                       "(exit 1 when they differ from the stored ones)")
    p.add_argument("folder", type=pathlib.Path)
    p.add_argument("--partial", action="store_true", help="also evaluate a run that ended early (DIR.partial)")
    p.add_argument("--force", action="store_true",
                   help="write over subtasks.csv and evaluation.csv instead of beside them (*.reevaluated.csv)")
    p.set_defaults(func=_cmd_evaluate)
    p = sub.add_parser("filmstrip", help="draw a run folder's filmstrip: the middle and the end of every step, "
                       "and where two body parts came within 4 mm, from two views")
    p.add_argument("folder", type=pathlib.Path)
    p.add_argument("--out", type=pathlib.Path, default=None, help="PNG to write (default: DIR/filmstrip.png)")
    p.set_defaults(func=_cmd_filmstrip)
    p = sub.add_parser("video", help="an MP4 of one or several run folders side by side, in sync and in real time, "
                       "each captioned with its step (front view)")
    p.add_argument("folders", type=pathlib.Path, nargs="+")
    p.add_argument("--out", type=pathlib.Path, required=True, help="the MP4 to write")
    p.add_argument("--fps", type=float, default=None, help="frames per second of simulated time (default 30)")
    p.set_defaults(func=_cmd_video)
    p = sub.add_parser("export", help="write a run folder's log.parquet as log.csv beside it (every run folder "
                       "of a reproduction folder)")
    p.add_argument("folder", type=pathlib.Path)
    p.add_argument("--csv", action="store_true", required=True, help="as CSV (the one export format)")
    p.set_defaults(func=_cmd_export)
    p = sub.add_parser("reproduce", help="run both controllers and reproduce Figure 3 (the main job)")
    p.add_argument("--out", type=pathlib.Path, default=None,
                   help="the reproduction folder (default results/latest; with --touch results/touch)")
    p.add_argument("--touch", action="store_true", help="the paper's controllers with and without touches (the "
                   "touch Macarena, self-contact on): their Figure 3 columns and the test of the paper's "
                   "explanation of 7-8")
    p.add_argument("--force", action="store_true", help="replace an existing reproduction folder (its runs whose "
                   "inputs, code and versions are unchanged are kept, not simulated again)")
    p.add_argument("--rerun", action="store_true", help="simulate every run, even those --force would keep")
    p.add_argument("--no-playback", action="store_true",
                   help="skip the Meshcat playback (playback.html: every run side by side)")
    p.add_argument("--jobs", type=int, default=None,
                   help="runs at a time, each in its own process (default: one per core; 1: all in this process)")
    p.set_defaults(func=_cmd_reproduce)
    p = sub.add_parser("optimize", help="search the scenario's `search:` parameters for the least jerk, on Dask")
    p.add_argument("scenario", type=pathlib.Path, help="scenario file with a search: block")
    p.add_argument("--budget", type=int, required=True, help="trials in all (a resumed search counts its earlier ones)")
    p.add_argument("--out", type=pathlib.Path, required=True,
                   help="search folder (study.db, trials.csv, best_scenario.yaml)")
    p.add_argument("--workers", type=int, default=1, help="LocalCluster worker processes (default 1)")
    p.add_argument("--scheduler", default=None, help="an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--seed", type=int, default=None, help="the sampler's seed (with one worker: reproducible)")
    p.add_argument("--resume", action="store_true", help="continue the search stored in --out")
    p.set_defaults(func=_cmd_optimize)
    p = sub.add_parser("diagram", help="write each controller's Diagram as Graphviz DOT (and SVG)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("diagrams"))
    p.add_argument("--dot-only", action="store_true", help="do not render SVG (no Graphviz needed)")
    p.set_defaults(func=_cmd_diagram)
    argv = sys.argv[1:] if argv is None else argv
    from adonis_drake.sim.simulate import Terminated, interrupted_once

    try:
        with interrupted_once():  # Ctrl-C or SIGTERM ends a run, keeping and saying what was computed
            if argv and argv[0] == "bench":
                from adonis_drake.app.bench import main as bench_main

                return bench_main(argv[1:])
            if argv and argv[0] == "plans":
                from adonis_drake.app.plans import main as plans_main

                return plans_main(argv[1:])
            args = parser.parse_args(argv)
            return int(args.func(args))
    except AdonisError as e:
        print(f"adonis-drake: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as e:
        terminated = isinstance(e, Terminated) or "SIGTERM" in str(e)
        print(f"adonis-drake: {interrupt_message(e)}", file=sys.stderr)
        return 143 if terminated else 130


if __name__ == "__main__":
    sys.exit(main())
