"""Plans as data (planning/plan_store.py): a plan file reads back to the same bits at any size, an
unreadable one is replanned with one warning line, the key moves with the solvers' versions, and
every committed scenario and dance runs on the plans shipped in data/plans/."""

import numpy as np
import pytest

from adonis_drake.app.plans import committed_runs, stale_plans
from adonis_drake.model import JOINT_NAMES, REPO_ROOT
from adonis_drake.planning import plan_store
from adonis_drake.planning.key_postures import KeyPosture, PosturePlan, ViaPosture


@pytest.fixture(autouse=True)
def _fresh_memory(monkeypatch):
    """Each test sees the plan store as a new process does: nothing in memory."""
    monkeypatch.setattr(plan_store, "_memo", {})


def _postures(steps: int, vias: int, seed: int = 0) -> PosturePlan:
    """A plan of `steps` key postures with `vias` vias each, with awkward numbers (-0.0, subnormals)."""
    rng = np.random.default_rng(seed)

    def joints():
        values = rng.normal(scale=40.0, size=len(JOINT_NAMES))
        values[:2] = (-0.0, 5e-324)
        return {n: float(x) for n, x in zip(JOINT_NAMES, values, strict=True)}

    return PosturePlan(source="a test's plan", postures=[
        KeyPosture(subtask=k + 1, note=f"step {k + 1}, with a comma, and: a colon", joints_deg=joints(),
                   timed=k % 2 == 1,
                   vias=[ViaPosture(fraction=(j + 1) / (vias + 1), note=f"via {j}", joints_deg=joints())
                         for j in range(vias)]) for k in range(steps)])


def _bits(postures: PosturePlan) -> list:
    return [(p.subtask, p.note, p.timed, np.array(list(p.joints_deg.values())).view(np.int64).tolist(),
             [(v.note, np.float64(v.fraction).view(np.int64).item(),
               np.array(list(v.joints_deg.values())).view(np.int64).tolist()) for v in p.vias])
            for p in postures.postures]


def test_a_plan_reads_back_bit_for_bit(tmp_path):
    plan = _postures(steps=14, vias=3)
    back = plan_store.load_postures(plan_store.save_postures(tmp_path / "p.npz", plan, kind="test", key="k"))
    assert back.source == plan.source and _bits(back) == _bits(plan)
    assert list(back.postures[0].joints_deg) == list(JOINT_NAMES)


def test_a_thirty_step_cartesian_sized_plan_has_no_size_limit(tmp_path):
    """30 steps of 60 timed vias each, the shape of a 30-step `path: cartesian` plan (2.7 times the
    Macarena's, whose YAML cache was 0.66 MB against the old loader's 1 MB cap)."""
    plan = _postures(steps=30, vias=60)
    path = plan_store.save_postures(tmp_path / "p.npz", plan, kind="cartesian_paths", key="k")
    assert _bits(plan_store.load_postures(path)) == _bits(plan)


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty", "another format", "a header that is no object"])
def test_an_unreadable_plan_file_is_replanned_with_one_warning(tmp_path, capsys, damage):
    plan, calls = _postures(steps=3, vias=1), []
    key = f"key-{damage.replace(' ', '-')}"
    path = plan_store.plan_path(tmp_path, "test", key)
    plan_store.save_postures(path, _postures(steps=3, vias=1, seed=1), kind="test", key=key)
    data = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "garbage":
        path.write_bytes(b"\x00not a zip file" * 10)
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "another format":
        np.savez(path, header=np.array('{"format": 0}'))
    else:
        arrays = dict(np.load(path))
        np.savez(path, **{**arrays, "header": np.array("[1, 2]")})

    def planner():
        calls.append(1)
        return plan

    got = plan_store.stored_postures("test", key, planner, cache_dir=tmp_path)
    err = capsys.readouterr().err.strip().splitlines()
    assert calls == [1] and _bits(got) == _bits(plan)
    assert len(err) == 1 and err[0].startswith(f"warning: {path}: ") and err[0].endswith("planning again")
    assert _bits(plan_store.load_postures(path)) == _bits(plan)  # the cache holds the new plan


def test_a_plan_that_cannot_be_cached_is_still_returned_with_a_warning(tmp_path, capsys):
    cache = tmp_path / "cache"
    cache.write_text("a file where the cache folder should be")  # mkdir fails: NotADirectoryError, an OSError
    plan = _postures(steps=2, vias=1)
    assert plan_store.stored_postures("test", "k", lambda: plan, cache_dir=cache) is plan
    assert "could not be cached" in capsys.readouterr().err


def test_the_key_moves_with_the_solvers_versions(monkeypatch):
    inputs = {"dance": [1, 2, 3]}
    before = plan_store.plan_key("ik_postures", inputs)
    assert plan_store.plan_key("ik_postures", inputs) == before
    assert plan_store.plan_key("cartesian_paths", inputs) != before
    versions = dict(plan_store.solver_versions())
    monkeypatch.setattr(plan_store, "solver_versions", lambda: {**versions, "drake": "1.99.0"})
    assert plan_store.plan_key("ik_postures", inputs) != before


def test_shipped_only_names_the_missing_file_and_the_command(tmp_path):
    with plan_store.shipped_only(), pytest.raises(plan_store.PlanNotShippedError) as info:
        plan_store.stored_postures("ik_postures", "0" * 64, lambda: pytest.fail("planned"), cache_dir=tmp_path)
    assert str(plan_store.SHIPPED_DIR / "ik_postures" / f"{'0' * 64}.npz") in str(info.value)
    assert "make plans" in str(info.value)


def test_every_committed_scenario_and_dance_runs_on_shipped_plans():
    """Stale shipped plans (a planner, the model, a dance or a solver version changed) are named
    here with the command that refreshes them; nothing is planned."""
    runs = [what for what, _ in committed_runs()]
    # The 17 scenarios (the touch Macarena's three among them: its dance is theirs alone), and the five
    # dances no scenario dances (wave_hello, arm_above_head, reaches_together, shoulders_together,
    # macarena_gaze) under the three standard scenarios each.
    assert "scenarios/touch_macarena_force_field.yaml" in runs
    assert not any(what.startswith("tasks/macarena_touch.yaml") for what in runs)
    assert len(runs) == 17 + 5 * 3 and "tasks/wave_hello.yaml under scenarios/macarena_force_field.yaml" in runs
    assert "tasks/arm_above_head.yaml under scenarios/macarena_joint_torque.yaml" in runs
    assert "tasks/reaches_together.yaml under scenarios/macarena_force_field.yaml" in runs
    assert "tasks/macarena_gaze.yaml under scenarios/macarena_force_field.yaml" in runs
    assert "tasks/reaches_together.yaml under scenarios/macarena_operational_space.yaml" in runs
    stale = stale_plans()
    assert not stale, "\n".join(stale)
    assert all(p.stat().st_size > 0 for p in (REPO_ROOT / "data" / "plans").glob("*/*.npz"))


def test_planning_a_new_dance_says_so_step_by_step_and_caches_it(tmp_path, capsys, monkeypatch):
    """Off a terminal a planner prints one line per step (a bar on a terminal); the second time the
    plan comes from the cache, silently, with the same bits."""
    from adonis_drake.controllers.plan import plan_settings
    from adonis_drake.planning.ik_postures import plan_postures
    from adonis_drake.tasks import load_task

    dance = tmp_path / "reach.yaml"
    dance.write_text("name: reach\nsteps:\n  - {id: 1, description: the right hand to the right hip, duration_s: 1.0,\n"
                     "     do: !Reach {hand: right, landmark: right_hip, offset_T_m: [0.0, -0.03, 0.0]}}\n")
    task = load_task(dance)
    first = plan_postures(task, dance_path=dance, settings=plan_settings(), cache_dir=tmp_path / "cache")
    err = capsys.readouterr().err.splitlines()
    assert err == [f"planning key postures of {dance}: 2 steps", "  [1/2] subtask 1: key posture",
                   "  [2/2] subtask 1: path"]
    assert len(list((tmp_path / "cache").glob("ik_postures/*.npz"))) == 1
    monkeypatch.setattr(plan_store, "_memo", {})  # as a new process would, the second time
    again = plan_postures(task, dance_path=dance, settings=plan_settings(), cache_dir=tmp_path / "cache")
    assert capsys.readouterr().err == "" and _bits(again) == _bits(first)


def test_an_interrupted_plan_says_where_it_stopped():
    from adonis_drake.planning.progress import PlanProgress

    with pytest.raises(KeyboardInterrupt) as info, PlanProgress("key postures of dance.yaml", 3) as progress:
        progress.step("subtask 1: key posture")
        progress.step("subtask 2: key posture")
        raise KeyboardInterrupt  # as Ctrl-C raises it
    assert str(info.value) == ("interrupted by Ctrl-C (SIGINT) while planning key postures of dance.yaml, step 2 of 3 "
                               "(subtask 2: key posture); nothing of this plan is stored")
