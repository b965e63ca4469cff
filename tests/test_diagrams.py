"""The committed diagram pictures never go stale, name every system and port the design card
expects, and leave no port of a top-level system unconnected."""

import pathlib
import re

import pytest

from adonis_drake.app.bench import default_handles
from adonis_drake.app.diagram_files import diagram_dot

DIAGRAMS = pathlib.Path(__file__).resolve().parents[1] / "diagrams"
EXPECTED = {
    "joint-torque": ["joint_torque_macarena", "adonis_plant", "scene_graph", "desired_posture", "planned_dynamics",
                     "joint_pd", "desired_state", "estimated_state", "feedforward_torque", "actuation",
                     "subtask_schedule", "state_logger", "subtask_logger"],
    "force-field": ["force_field_macarena", "adonis_plant", "scene_graph", "force_field", "plant_state",
                    "spatial_forces", "equilibrium_points", "active_subtask", "control_point", "servo_command",
                    "servo", "command", "estimated_state", "actuation", "applied_spatial_force",
                    "state_logger", "subtask_logger", "equilibrium_points_logger", "control_point_logger"],
}


@pytest.mark.regression
@pytest.mark.parametrize("controller", list(EXPECTED))
def test_committed_dot_matches_a_fresh_build(controller):
    stem = controller.replace("-", "_")
    fresh = diagram_dot(controller)
    committed = (DIAGRAMS / f"{stem}.dot").read_text()
    assert fresh == committed, f"diagrams/{stem}.dot is stale: run make diagrams"
    for name in EXPECTED[controller]:
        assert re.search(rf"\b{name}\b", fresh), name
    assert (DIAGRAMS / f"{stem}.svg").read_text().lstrip().startswith(("<?xml", "<svg"))


@pytest.mark.parametrize("controller", list(EXPECTED))
def test_every_port_of_the_controller_systems_is_connected(controller):
    """Every input of every top-level system is fed and every output of a controller system is
    read (the plant's and scene graph's optional ports aside)."""
    diagram = default_handles(controller).diagram
    connections = diagram.connection_map()
    fed = {(dst[0].get_name(), int(dst[1])) for dst in connections}
    read = {(src[0].get_name(), int(src[1])) for src in connections.values()}
    for system in diagram.GetSystems():
        if system.get_name() in ("adonis_plant", "scene_graph"):
            continue
        for i in range(system.num_input_ports()):
            assert (system.get_name(), i) in fed, (system.get_name(), system.get_input_port(i).get_name())
        if not system.get_name().endswith("_logger"):
            for i in range(system.num_output_ports()):
                assert (system.get_name(), i) in read, (system.get_name(), system.get_output_port(i).get_name())



@pytest.mark.parametrize("controller", list(EXPECTED))
def test_every_port_in_the_depth_one_diagram_is_named(controller):
    """No port of any system the depth-1 picture shows keeps Drake's default name (u0, y0, ...)."""
    diagram = default_handles(controller).diagram
    for system in diagram.GetSystems():
        ports = [system.get_input_port(i) for i in range(system.num_input_ports())]
        ports += [system.get_output_port(i) for i in range(system.num_output_ports())]
        assert not [p.get_name() for p in ports if re.fullmatch(r"[uy]\d+", p.get_name())], system.get_name()
