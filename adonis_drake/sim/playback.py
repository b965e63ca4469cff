"""Meshcat playback: a localhost-only Meshcat, a recording visualizer, and the self-contained HTML."""

from __future__ import annotations

import logging

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.systems.framework import DiagramBuilder

from adonis_drake.model import Adonis

# Playback frame rate, Hz: smooth to the eye, and about 2 MB of HTML for the whole dance.
PLAYBACK_RATE_HZ = 30.0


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


# Where the playback's camera starts: in front of Adonis and to its left, a little above the
# shoulders, looking at the chest (world frame, m): a front three-quarter view, as the filmstrips.
PLAYBACK_CAMERA_W = (2.0, 1.4, 1.7)
PLAYBACK_TARGET_W = (0.0, 0.0, 1.35)


def add_recording_visualizer(builder: DiagramBuilder, adonis: Adonis, meshcat: Meshcat) -> MeshcatVisualizer:
    """Adds an illustration visualizer to `builder` that records frames for playback, with the
    camera at a front three-quarter view."""
    params = MeshcatVisualizerParams(publish_period=1.0 / PLAYBACK_RATE_HZ, role=Role.kIllustration)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, adonis.scene_graph, meshcat, params)
    visualizer.set_name("meshcat_visualizer")
    meshcat.SetCameraPose(np.array(PLAYBACK_CAMERA_W), np.array(PLAYBACK_TARGET_W))
    return visualizer


def playback_html(meshcat: Meshcat, visualizer: MeshcatVisualizer) -> str:
    """Publishes the recording and returns Meshcat's self-contained HTML (no internet needed)."""
    visualizer.StopRecording()
    visualizer.PublishRecording()
    return meshcat.StaticHtml()
