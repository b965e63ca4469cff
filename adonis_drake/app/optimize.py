"""`adonis-drake optimize SCENARIO.yaml --budget N --out DIR`: a jerk-minimising search over the
scenario's controller parameters (its `search:` block), trials run on Dask distributed.

Choices:
- **Optuna** proposes the parameters (CMA-ES by default, TPE, or NSGA-II for two objectives): a
  well-kept library with ask-and-tell, seeds and an SQLite storage (`DIR/study.db`) to which every
  trial is written as it finishes, so `--resume` continues a killed search without losing one.
- **Dask distributed** runs the trials: a `LocalCluster` of `--workers` single-threaded processes
  by default, or an existing cluster (`--scheduler tcp://host:port`). A trial is a plain task: the
  scenario as YAML text and the parameters as a dict go in (Drake objects do not pickle), each
  worker builds its own diagram, and numbers come out. A worker that dies fails its trial only.
- The **cost** of a trial is the objective (the median, or the sum, over the subtasks of squared
  jerk over the via-point bound) plus `PENALTY` for every goal not reached, for clearance below
  zero and for a joint beyond its limits; a run that diverges or fails is a failed trial.
- The first trial is the scenario's own setting (the hand-tuned start), so the search reports how
  far it improved on it.
"""

import dataclasses
import functools
import logging
import pathlib
import signal
import sys
import threading
import time
import warnings

import numpy as np
import pandas as pd
from pydrake.common.yaml import yaml_load_typed

from adonis_drake.app.files import output_folder
from adonis_drake.app.runs import input_hash
from adonis_drake.app.search_space import DURATION_PREFIX, check_search, parameter_value, with_parameters
from adonis_drake.errors import AdonisError, interrupted_while
from adonis_drake.sim.scenario import Scenario, SearchConfig, dump_scenario, load_scenario, validate_scenario
from adonis_drake.tasks.yaml_loading import field_error

PENALTY = 1e4  # added to the cost per goal not reached, for clearance < 0, for a joint limit passed
SCHEDULER_TIMEOUT_S = 10.0
CMA_SIGMA0 = 0.15  # CMA-ES's first step, as a fraction of each parameter's range (Optuna searches in [0, 1])
STUDY_NAME = "search"


class SearchError(AdonisError):
    """A search that cannot run (its scheduler unreachable, its folder in use or of another search)."""


# ----- one trial (runs on a Dask worker) -----
@functools.cache
def _limits_deg() -> dict[str, tuple[float, float]]:
    """The model's joint limits, deg: read once per worker process, not once per trial."""
    from adonis_drake.model import make_adonis_diagram
    from adonis_drake.tasks import model_limits_deg

    return model_limits_deg(make_adonis_diagram()[1])


def run_trial(scenario_yaml: str, values: dict[str, float]) -> dict:
    """Runs the scenario (YAML text) with the parameters set and returns the trial's numbers:
    cost, objective, the dance's duration, goals missed, clearance, joint limits passed."""
    from adonis_drake.app.runs import run_scenario
    scenario = with_parameters(yaml_load_typed(schema=Scenario, data=scenario_yaml), values)
    result = run_scenario(scenario, progress=False)
    table, evaluation = result.subtasks, result.evaluation
    done = table[table["applicable"]]
    ratios = evaluation["jerk_over_via_bound"].dropna().to_numpy()
    objective = (float(np.median(ratios)) if scenario.search.objective == "median_jerk_over_via_bound"
                 else float(np.sum(ratios))) if len(ratios) else float("nan")
    limits = _limits_deg()
    q_deg = np.degrees(result.log.q)
    passed = int(sum(np.any((q_deg[:, i] < lo - 1.0) | (q_deg[:, i] > hi + 1.0))
                     for i, (lo, hi) in enumerate(limits.values())))
    missed = int((~done["reached"].astype(bool)).sum())
    clearance = float(done["min_clearance_m"].min())
    cost = objective + PENALTY * (missed + (clearance < 0) + passed)
    return {"cost": cost, "objective": objective, "duration_s": float(done["duration_s"].sum()),
            "goals_missed": missed, "min_clearance_m": clearance, "joint_limits_passed": passed}


# ----- the search -----
def search_client(scheduler: str | None, workers: int):
    """A Dask client: on an existing scheduler (SearchError within SCHEDULER_TIMEOUT_S if it cannot
    be reached), else on a LocalCluster of `workers` single-threaded worker processes."""
    import dask
    from distributed import Client, LocalCluster

    # A trial whose worker dies fails at once (Dask would retry it on another worker 3 times), and
    # it fails alone: a worker holds no queued trial besides the one it runs (with the default
    # saturation of 1.1 a one-thread worker may hold two, and a dying trial took the other with it).
    # An existing scheduler (--scheduler) keeps its own settings.
    dask.config.set({"distributed.scheduler.allowed-failures": 0, "distributed.scheduler.worker-saturation": 1.0})
    if scheduler:
        try:
            return Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S:g}s")
        except ValueError as e:  # distributed's parse of the address
            raise SearchError(f"--scheduler {scheduler}: not a scheduler address (e.g. tcp://host:8786): {e}") from None
        except (OSError, TimeoutError) as e:
            raise SearchError(f"--scheduler {scheduler}: could not reach a Dask scheduler within "
                              f"{SCHEDULER_TIMEOUT_S:g} s ({e})") from None
    # Everything on loopback, the dashboard on a free port: a search opens no port to the network
    # (`dashboard_address=None` still starts the dashboard, on 8787).
    # The workers ignore Ctrl-C, which reaches the whole process group: this process stops the search
    # and closes them (each printed a traceback of its own). They inherit the disposition they are
    # started with.
    ignoring = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if ignoring else None
    try:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0")
    finally:
        if ignoring:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster)


def _check_same_study(storage_path: pathlib.Path, scenario_path: pathlib.Path, inputs_sha256: str) -> None:
    """SearchError unless the study stored at `storage_path` ran the same inputs: its trials' costs
    would otherwise be mixed with another scenario's."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        attrs = optuna.load_study(study_name=STUDY_NAME, storage=f"sqlite:///{storage_path}").user_attrs
    except Exception as e:  # e.g. a file that is not a study
        raise SearchError(f"{storage_path}: not a search that can be resumed ({type(e).__name__}: {e})") from None
    stored = attrs.get("inputs_sha256")
    if stored is not None and stored != inputs_sha256:
        raise SearchError(f"{storage_path.parent}: the search stored here ran {attrs.get('scenario_path', '?')} "
                          f"(inputs SHA-256 {stored[:12]}...); {scenario_path} with the files it names now hashes "
                          f"to {inputs_sha256[:12]}...: resume with the scenario the search began with, or start "
                          f"a new search in another --out")


def _sampler(search: SearchConfig, seed: int | None, start: dict[str, float]):
    """The Optuna sampler; CMA-ES starts its search distribution at the scenario's own setting."""
    import optuna

    if search.sampler == "cmaes":
        # Optuna 4.9 deprecated x0 and sigma0 (to go in 6.0, hence the pin below 6 in pyproject.toml)
        # and names no replacement; without them CMA-ES would start at the middle of the bounds, not
        # at the setting the search improves on. Its FutureWarning says nothing a user can act on.
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="`(x0|sigma0)` has been deprecated", category=FutureWarning)
            return optuna.samplers.CmaEsSampler(x0=start, sigma0=CMA_SIGMA0, seed=seed,
                                                warn_independent_sampling=False)
    if search.sampler == "nsga2":
        return optuna.samplers.NSGAIISampler(seed=seed)
    return optuna.samplers.TPESampler(seed=seed)


@dataclasses.dataclass
class SearchResult:
    """What a search left in its folder, and its best."""

    out: pathlib.Path
    trials: pd.DataFrame  # one row per finished trial (trials.csv)
    best_values: dict[str, float]
    best_cost: float
    start_cost: float  # the scenario's own setting (the first trial)


def optimize(scenario_path: pathlib.Path | str, *, budget: int, out: pathlib.Path | str, workers: int = 1,
             scheduler: str | None = None, seed: int | None = None, resume: bool = False, progress: bool = True,
             trial_function=run_trial) -> SearchResult:
    """Runs the search (module docstring) and writes DIR/best_scenario.yaml, trials.csv and the
    convergence (and, with two objectives, Pareto) plot. Every input is checked before any trial."""
    import optuna
    from distributed import as_completed

    scenario_path = pathlib.Path(scenario_path)
    scenario = load_scenario(scenario_path)
    search = check_search(scenario, scenario_path, budget)
    if not isinstance(workers, int) or workers < 1:
        raise field_error(scenario_path, "--workers", f"expected a whole number >= 1, got {workers!r}")
    out = pathlib.Path(out)
    storage_path = out / "study.db"
    if storage_path.exists() and not resume:
        raise SearchError(f"{out}: a search is already stored here; --resume continues it, or choose another --out")
    if resume and not storage_path.exists():
        raise SearchError(f"{out}: no search to resume (no study.db)")
    runs_on = dataclasses.replace(scenario, only_subtasks=list(search.subtasks)) if search.subtasks else scenario
    task = validate_scenario(runs_on, scenario_path)  # the dance and the plan, before any trial
    scenario_yaml = dump_scenario(runs_on)
    for k, p in enumerate(search.parameters):
        if p.name.startswith(DURATION_PREFIX):
            subtask_id = int(p.name[len(DURATION_PREFIX):])
            timed = [s.id for s in task.subtasks if s.oscillation is None]
            if subtask_id not in timed:
                raise field_error(scenario_path, f"search.parameters[{k}].name", f"no subtask {subtask_id} with a "
                                  f"duration to tune in the dance; expected one of {timed}")
    start = {p.name: parameter_value(scenario, p.name, task) for p in search.parameters}
    for k, p in enumerate(search.parameters):
        if not p.low <= start[p.name] <= p.high:  # CMA-ES starts there; it refuses a start out of bounds
            raise field_error(scenario_path, f"search.parameters[{k}].low",
                              f"the search starts at the scenario's own {p.name} ({start[p.name]:g}), outside "
                              f"[{p.low:g}, {p.high:g}]: widen the bounds or set {p.name} inside them")
    inputs_sha256 = input_hash(runs_on)  # the scenario and every file it names: what the trials run
    if resume:
        _check_same_study(storage_path, scenario_path, inputs_sha256)
    output_folder(out)  # a file, or a folder that cannot be written: refused before the cluster starts
    # The client before the study: a scheduler that cannot be reached leaves no study behind.
    client = search_client(scheduler, workers)
    bar, finished = None, 0
    try:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        directions = ["minimize", "minimize"] if search.duration_objective else ["minimize"]
        study = optuna.create_study(study_name=STUDY_NAME, storage=f"sqlite:///{storage_path}", directions=directions,
                                    sampler=_sampler(search, seed, start), load_if_exists=resume)
        study.set_user_attr("inputs_sha256", inputs_sha256)
        study.set_user_attr("scenario_path", str(scenario_path))
        for trial in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
            study.tell(trial.number, state=optuna.trial.TrialState.FAIL)  # killed with the last search
        if not study.trials:
            study.enqueue_trial(start)
        finished = sum(t.state.is_finished() for t in study.trials)
        # The best cost so far, for the progress bar (kept here: reading the study re-reads its storage).
        best = min((t.values[0] for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE),
                   default=float("nan"))
        slots = len(client.scheduler_info()["workers"]) if scheduler else workers
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=budget, initial=min(finished, budget), desc="trials", unit="trial")
        began = time.perf_counter()
        pending = as_completed()
        in_flight = {}

        def submit() -> None:
            trial = study.ask()
            values = {p.name: trial.suggest_float(p.name, p.low, p.high, log=p.log) for p in search.parameters}
            future = client.submit(trial_function, scenario_yaml, values, pure=False, key=f"trial-{trial.number}")
            in_flight[future.key] = trial
            pending.add(future)
        while finished + len(in_flight) < budget and len(in_flight) < slots:
            submit()
        for future in pending:
            trial = in_flight.pop(future.key)
            try:
                numbers = future.result()
            except Exception as e:  # a failed run or a dead worker: this trial only
                trial.set_user_attr("error", f"{type(e).__name__}: {e}"[:500])
                study.tell(trial, state=optuna.trial.TrialState.FAIL)
            else:
                for key, value in numbers.items():
                    trial.set_user_attr(key, value)
                study.tell(trial, [numbers["cost"], numbers["duration_s"]] if search.duration_objective
                           else numbers["cost"])
                best = numbers["cost"] if not best <= numbers["cost"] else best  # (NaN: none yet)
            finished += 1
            if bar is not None:
                bar.set_postfix(best=f"{best:.4g}")
                bar.update(1)
            if finished + len(in_flight) < budget:
                submit()
    except KeyboardInterrupt as e:  # where the search stopped, and that what it found is kept
        raise interrupted_while(e, f"after {finished} of {budget} trials; {storage_path} keeps them: the same "
                                   f"command with --resume continues") from None
    finally:
        if bar is not None:
            bar.close()
        if isinstance(sys.exc_info()[1], KeyboardInterrupt):  # Ctrl-C: the trials in flight are cancelled
            logging.getLogger("distributed").setLevel(logging.ERROR)  # as they should be: no warnings about it
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None and not scheduler:
            cluster.close()
    return _write_results(study, scenario, scenario_path, search, out, time.perf_counter() - began)


def _write_results(study, scenario: Scenario, scenario_path, search: SearchConfig, out: pathlib.Path,
                   wall_s: float) -> SearchResult:
    import optuna

    rows = []
    for t in study.trials:
        if not t.state.is_finished():
            continue
        rows.append({"trial": t.number, "state": t.state.name, **{f"param_{k}": v for k, v in t.params.items()},
                     **{k: t.user_attrs.get(k, np.nan) for k in ("cost", "objective", "duration_s", "goals_missed",
                                                                  "min_clearance_m", "joint_limits_passed")},
                     "error": t.user_attrs.get("error", "")})
    trials = pd.DataFrame(rows)
    trials.to_csv(out / "trials.csv", index=False)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if not complete:
        raise SearchError(f"{out}: every trial failed (trials.csv says how); nothing to choose from")
    best = min(complete, key=lambda t: t.values[0])
    start_cost = complete[0].values[0] if complete[0].number == 0 else float("nan")
    best_scenario = dataclasses.replace(with_parameters(scenario, best.params), search=SearchConfig())
    header = (f"# The best of {len(complete)} trials of `adonis-drake optimize {scenario_path}` (cost "
              f"{best.values[0]:.6g}, the start's {start_cost:.6g}); runs with `adonis-drake run`.\n")
    (out / "best_scenario.yaml").write_text(header + dump_scenario(best_scenario))
    _plot(trials, search, out)
    (out / "search.txt").write_text(f"{len(trials)} trials ({len(complete)} complete) in {wall_s:.1f} s wall; best "
                                    f"cost {best.values[0]:.6g} at {best.params}; start {start_cost:.6g}\n")
    return SearchResult(out=out, trials=trials, best_values=dict(best.params), best_cost=float(best.values[0]),
                        start_cost=float(start_cost))


def _plot(trials: pd.DataFrame, search: SearchConfig, out: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = trials[trials["state"] == "COMPLETE"].sort_values("trial")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(done["trial"], done["cost"], "o", ms=3, label="trial")
    ax.plot(done["trial"], done["cost"].cummin(), "-", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel(f"cost ({search.objective} + penalties)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "convergence.png", dpi=90)
    plt.close(fig)
    if search.duration_objective:
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.plot(done["duration_s"], done["cost"], "o", ms=3)
        ax.set_xlabel("dance duration, s")
        ax.set_ylabel("cost")
        ax.set_yscale("log")
        fig.tight_layout()
        fig.savefig(out / "pareto.png", dpi=90)
        plt.close(fig)

