"""The `adonis-drake` command: model | hold | run | evaluate | diagram | reproduce | bench."""

from __future__ import annotations

import argparse
import pathlib
import sys

import numpy as np

from adonis_drake.controllers.registry import CONTROLLERS


class UsageError(ValueError):
    """The command line is incomplete (exit 2 with the message)."""


def _cmd_model(args: argparse.Namespace) -> int:
    from adonis_drake.model import make_adonis_diagram, summary_table

    _, adonis = make_adonis_diagram()
    print(summary_table(adonis))
    return 0


def _cmd_hold(args: argparse.Namespace) -> int:
    from adonis_drake.app.files import write_csv_atomic, write_manifest, write_text_atomic
    from adonis_drake.app.runs import prepare_run_folder
    from adonis_drake.sim.diagrams import make_hold_diagram
    from adonis_drake.sim.playback import make_local_meshcat, playback_html
    from adonis_drake.sim.simulate import run

    out = prepare_run_folder(args.out, args.force)
    meshcat = make_local_meshcat()
    handles = make_hold_diagram(duration_s=args.duration, meshcat=meshcat)
    log = run(handles)
    frame = log.to_frame()
    write_csv_atomic(out / "log.csv", frame)
    html = write_text_atomic(out / "playback_hold.html", playback_html(meshcat, handles.visualizer))
    drift_deg = float(np.degrees(np.max(np.abs(log.q))))
    summary = (f"neutral hold under gravity-compensated PD: {args.duration:g} s simulated in "
               f"{log.wall_time_s:.2f} s wall (real-time factor {log.real_time_factor:.1f}); "
               f"largest joint drift {drift_deg:.3g} deg; playback {html}\n")
    write_text_atomic(out / "summary.txt", summary)
    write_manifest(out / "manifest.json", config={"controller": "hold", "duration_s": args.duration})
    print(summary, end="")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    import dataclasses

    from adonis_drake.app.runs import run_scenario
    from adonis_drake.sim.scenario import default_scenario_path, load_scenario, with_overrides

    if args.scenario is None and args.controller is None:
        raise UsageError("run needs a scenario file or --controller (e.g. adonis-drake run "
                         "scenarios/macarena_force_field.yaml)")
    path = args.scenario if args.scenario is not None else default_scenario_path(args.controller)
    scenario = with_overrides(load_scenario(path), controller_name=args.controller, dance_path=args.task)
    if args.playback:
        scenario = dataclasses.replace(scenario, output=dataclasses.replace(scenario.output, playback=True))
    out = args.out or (pathlib.Path(scenario.output.folder) if scenario.output.folder
                       else pathlib.Path("runs") / pathlib.Path(path).stem)
    result = run_scenario(scenario, scenario_path=path, out=out, force=args.force)
    print((result.out / "summary.txt").read_text(), end="")
    print(f"run folder: {result.out}")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from adonis_drake.app.runs import evaluate_run_folder

    table, evaluation = evaluate_run_folder(args.folder)
    print(evaluation.to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    print(f"rewrote {args.folder / 'subtasks.csv'} and {args.folder / 'evaluation.csv'} from the log")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from adonis_drake.app.reproduce import reproduce

    result = reproduce(args.out, force=args.force, playback=not args.no_playback)
    print((result.out / "summary.txt").read_text(), end="")
    print(f"reproduction folder: {result.out}")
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
    p.add_argument("--force", action="store_true", help="overwrite an existing run folder")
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
    p.add_argument("--force", action="store_true", help="overwrite an existing run folder")
    p.add_argument("--playback", action="store_true", help="also write a Meshcat playback HTML")
    p.set_defaults(func=_cmd_run)
    p = sub.add_parser("bench", help="benchmark the dances (prints a table, writes bench.json)", add_help=False)
    p.set_defaults(func=None)
    p = sub.add_parser("evaluate", help="recompute a run folder's tables from its saved log.csv")
    p.add_argument("folder", type=pathlib.Path)
    p.set_defaults(func=_cmd_evaluate)
    p = sub.add_parser("reproduce", help="run both controllers and reproduce Figure 3 (the main job)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results/latest"))
    p.add_argument("--force", action="store_true", help="overwrite an existing reproduction folder")
    p.add_argument("--no-playback", action="store_true", help="skip the Meshcat playback HTML files")
    p.set_defaults(func=_cmd_reproduce)
    p = sub.add_parser("diagram", help="write each controller's Diagram as Graphviz DOT (and SVG)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("diagrams"))
    p.add_argument("--dot-only", action="store_true", help="do not render SVG (no Graphviz needed)")
    p.set_defaults(func=_cmd_diagram)
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "bench":
        from adonis_drake.app.bench import main as bench_main

        return bench_main(argv[1:])
    args = parser.parse_args(argv)
    from adonis_drake.sim.simulate import KeyboardInterruptWithLog, SimulationDivergedError
    from adonis_drake.tasks import TaskError

    try:
        return int(args.func(args))
    except (FileExistsError, FileNotFoundError, TaskError, SimulationDivergedError, UsageError) as e:
        print(f"adonis-drake: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterruptWithLog as e:
        print(f"adonis-drake: interrupted; {e.args[0]}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
