"""docs/new_dance.md: its example is tasks/wave_hello.yaml, and both controllers dance it from the
file alone (no plan file): every goal reached, the wave at the requested frequency and amplitude,
every pair of body parts apart."""

import dataclasses
import re

import pytest

from adonis_drake.app.runs import run_scenario
from adonis_drake.model import REPO_ROOT
from adonis_drake.sim.scenario import default_scenario_path, load_scenario

DANCE = REPO_ROOT / "tasks" / "wave_hello.yaml"
TUTORIAL = REPO_ROOT / "docs" / "new_dance.md"

pytestmark = pytest.mark.slow


def test_the_tutorial_shows_the_dance_file_as_it_is():
    blocks = re.findall(r"```yaml\n(.*?)```", TUTORIAL.read_text(), flags=re.S)
    assert len(blocks) >= 2 and blocks[0] == DANCE.read_text()
    assert blocks[1] == (REPO_ROOT / "tasks" / "reaches_together.yaml").read_text()  # the second example
    assert len([line for line in DANCE.read_text().splitlines() if line.strip()]) <= 10


@pytest.mark.parametrize("controller", ["joint-torque", "force-field"])
def test_both_controllers_dance_the_tutorials_dance(controller):
    path = default_scenario_path(controller)
    scenario = dataclasses.replace(load_scenario(path), dance_path=str(DANCE))
    table = run_scenario(scenario, scenario_path=path, progress=False).subtasks
    assert len(table) == 3 and table["reached"].all(), table[["subtask", "goal_status"]]
    assert (table["min_clearance_m"] >= 0).all()
    wave = table.set_index("subtask").loc[2]
    assert abs(wave["oscillation_frequency_hz"] - 1.0) <= 0.05 and abs(wave["oscillation_amplitude_ratio"] - 1) <= 0.2
