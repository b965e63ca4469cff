"""Meshcat playback from run logs: a localhost-only Meshcat and one self-contained HTML page in
which the runs dance side by side, each to its own logged states."""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np
import pandas as pd
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from adonis_drake.model import JOINT_NAMES, add_adonis

# Playback frame rate, Hz: smooth to the eye, and ~1 kB of HTML a frame per run (Meshcat's own
# script, ~2.2 MB, is in the page once however many runs it shows).
PLAYBACK_RATE_HZ = 30.0
# Between the runs shown side by side, along the world's y axis (m): wider than the shoulders and
# an arm's reach across the body.
SPACING_M = 1.0
# Where the camera starts: in front of the runs and to their left, a little above the shoulders,
# looking at the chest of the middle one (world frame, m, for one run; further back for more).
CAMERA_W = np.array([2.0, 1.4, 1.7])
TARGET_W = np.array([0.0, 0.0, 1.35])


def make_local_meshcat(*, announce: bool = False) -> Meshcat:
    """A Meshcat server bound to localhost only (the default binds every interface) on a free port.

    A playback only records into it, so Drake's "Meshcat listening for connections at ..." line is
    held back unless `announce` (someone is to open the live page)."""
    logger = logging.getLogger("drake")  # pydrake routes Drake's C++ log through Python's logging
    before = logger.level
    if not announce:
        logger.setLevel(logging.WARNING)
    try:
        return Meshcat(MeshcatParams(host="localhost", port=None))
    finally:
        logger.setLevel(before)


def playback_html(logs: Mapping[str, pd.DataFrame]) -> str:
    """Meshcat's self-contained HTML (no internet needed) of each run log (a table with `time_s`
    and `q_<joint>`), side by side left to right in the mapping's order, each under its name in
    Meshcat's scene tree (where a run can be hidden).

    Every run plays its own logged states at PLAYBACK_RATE_HZ and holds its last pose once it has
    ended. The page is recorded from the logs after the runs, not during them, so one page can
    hold several runs and the simulations carry no visualizer."""
    meshcat = make_local_meshcat()
    builder = DiagramBuilder()
    adonis = add_adonis(builder, self_contact=False)  # for its visual geometry and kinematics only
    visualizers = {name: MeshcatVisualizer.AddToBuilder(builder, adonis.scene_graph, meshcat, MeshcatVisualizerParams(
        role=Role.kIllustration, prefix=name)) for name in logs}
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = adonis.plant.GetMyContextFromRoot(context)
    middle = (len(logs) - 1) / 2
    meshcat.SetCameraPose(TARGET_W + (CAMERA_W - TARGET_W) * (1 + 0.45 * middle), TARGET_W)
    meshcat.StartRecording(PLAYBACK_RATE_HZ, set_visualizations_while_recording=False)
    for i, (name, log) in enumerate(logs.items()):
        # +y is on the camera's left: the first run leftmost.
        meshcat.SetTransform(f"/drake/{name}", RigidTransform([0.0, SPACING_M * (middle - i), 0.0]))
        time_s = log["time_s"].to_numpy()
        q = log[[f"q_{joint}" for joint in JOINT_NAMES]].to_numpy()
        visualizer_context = visualizers[name].GetMyContextFromRoot(context)
        for t in np.arange(0.0, time_s[-1], 1.0 / PLAYBACK_RATE_HZ):
            row = min(int(np.searchsorted(time_s, t)), len(time_s) - 1)  # the first logged state at or after t
            adonis.plant.SetPositions(plant_context, q[row])
            context.SetTime(t)
            visualizers[name].ForcedPublish(visualizer_context)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    return meshcat.StaticHtml()
