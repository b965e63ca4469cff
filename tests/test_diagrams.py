"""The committed diagram pictures never go stale, and name the systems the design expects."""

import pathlib

import pytest

from adonis_drake.diagram_files import diagram_dot

DIAGRAMS = pathlib.Path(__file__).resolve().parents[1] / "diagrams"
EXPECTED = {
    "joint-torque": ["joint_torque_macarena", "adonis_plant", "scene_graph", "posture_feedforward",
                     "joint_pd_feedback", "joint_pd_torque", "subtask_clock", "state_logger"],
    "force-field": ["force_field_macarena", "adonis_plant", "scene_graph", "force_field", "servo_gains",
                    "force_field_state", "state_logger", "trace_logger",
                    "active_subtask_of_trace",
                    "spatial_forces", "applied_spatial_force"],
}


@pytest.mark.parametrize("controller", list(EXPECTED))
def test_committed_dot_matches_a_fresh_build(controller):
    stem = controller.replace("-", "_")
    fresh = diagram_dot(controller)
    committed = (DIAGRAMS / f"{stem}.dot").read_text()
    assert fresh == committed, f"diagrams/{stem}.dot is stale: run make diagrams"
    for name in EXPECTED[controller]:
        assert name in fresh, name
    assert (DIAGRAMS / f"{stem}.svg").read_text().lstrip().startswith(("<?xml", "<svg"))
