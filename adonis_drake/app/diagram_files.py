"""The diagrams' pictures: canonical Graphviz DOT of each controller's Diagram, rendered to SVG."""

import pathlib
import re

from adonis_drake.app.files import output_folder, write_text_atomic
from adonis_drake.controllers.registry import CONTROLLERS
from adonis_drake.sim.diagrams import make_macarena_diagram
from adonis_drake.sim.scenario import default_scenario_path, load_scenario

# Depth 1 shows the top-level systems (plant, controller pieces, loggers) without the plant's internals.
GRAPHVIZ_MAX_DEPTH = 1


def canonical_dot(dot: str) -> str:
    """DOT text that is the same run after run: Drake names the diagram, its clusters and its
    systems' nodes by process-wide system ids and lists edges in set order, so the ids are
    renumbered by first appearance and the edges sorted."""
    ids: dict[str, str] = {}

    def rename(match: re.Match) -> str:
        ids.setdefault(match.group(2), str(len(ids)))
        return f"{match.group(1)}ID{ids[match.group(2)]}"

    dot = re.sub(r"(digraph _|cluster|\bs)(\d+)(?=\D)", rename, dot)
    lines = dot.splitlines()
    edges = sorted(line for line in lines if "->" in line)
    rest = [line for line in lines if "->" not in line]
    closing = len(rest) - 1 - rest[::-1].index("}")
    return "\n".join(rest[:closing] + edges + rest[closing:]) + "\n"


def diagram_dot(controller: str) -> str:
    """The canonical DOT text of the controller's Macarena diagram (its default scenario)."""
    handles = make_macarena_diagram(load_scenario(default_scenario_path(controller)))
    return canonical_dot(handles.diagram.GetGraphvizString(max_depth=GRAPHVIZ_MAX_DEPTH))


def write_diagrams(out: pathlib.Path | str = "diagrams", *, svg: bool = True) -> list[pathlib.Path]:
    """Writes <controller>.dot (and .svg, through pydot and Graphviz's dot) for each controller."""
    out = output_folder(out)
    written = []
    for controller, entry in CONTROLLERS.items():
        stem = entry.stem
        dot = diagram_dot(controller)
        written.append(write_text_atomic(out / f"{stem}.dot", dot))
        if svg:
            import pydot

            (graph,) = pydot.graph_from_dot_data(dot)
            written.append(write_text_atomic(out / f"{stem}.svg", graph.create_svg().decode()))
    return written
