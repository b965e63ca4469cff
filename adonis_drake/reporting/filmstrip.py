"""Filmstrips of any run: the middle and the end pose of every step it performs (and where two body
parts came within 4 mm), from the front and the three-quarter front, rendered headless by Drake's
`RenderEngineVtk` from the run's logged postures."""

from __future__ import annotations

import math
import pathlib
import textwrap

import numpy as np
import pandas as pd
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo

from adonis_drake.evaluation.metrics import subtask_windows
from adonis_drake.model import JOINT_NAMES, add_adonis
from adonis_drake.tasks import Task

# Where the camera looks from: yaw about the vertical from straight ahead (+x), degrees; distance
# and height of the eye and the chest point it aims at, m.
VIEWS_DEG = {"front": 0.0, "three-quarter front": 35.0}
CAMERA_DISTANCE_M = 2.8
CAMERA_HEIGHT_M = 1.45
FIELD_OF_VIEW_DEG = 30.0

# A step's closest approach is shown too where two bodies came closer than this (m: nearer than the
# hanging forearm is to the pelvis at rest, 5 mm), unless it is within CLOSEST_APART_S of the
# middle or the end already shown.
CLOSE_M = 0.004
CLOSEST_APART_S = 0.1


class PoseRenderer:
    """Adonis at a posture, rendered to an RGB image by VTK (no display needed)."""

    def __init__(self, width: int = 240, height: int = 300):
        self.size = (width, height)
        builder = DiagramBuilder()
        self.adonis = add_adonis(builder, self_contact=True)
        self.adonis.scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
        self._diagram = builder.Build()
        self._context = self._diagram.CreateDefaultContext()
        self._plant_context = self.adonis.plant.GetMyMutableContextFromRoot(self._context)
        self._sg_context = self.adonis.scene_graph.GetMyContextFromRoot(self._context)
        core = RenderCameraCore("vtk", CameraInfo(width, height, math.radians(FIELD_OF_VIEW_DEG)),
                                ClippingRange(0.1, 10.0), RigidTransform())
        self._camera = ColorRenderCamera(core)

    @staticmethod
    def X_WC(yaw_deg: float) -> RigidTransform:
        """The camera's pose: on a circle around the body at `yaw_deg`, looking at its centre line
        (the camera frame's z is the view direction, x the image's right, y its down)."""
        yaw = math.radians(yaw_deg)
        p_WC = np.array([CAMERA_DISTANCE_M * math.cos(yaw), CAMERA_DISTANCE_M * math.sin(yaw), CAMERA_HEIGHT_M])
        return RigidTransform(RollPitchYaw(-math.pi / 2, 0.0, math.pi / 2 + yaw).ToRotationMatrix(), p_WC)

    def render(self, q: np.ndarray, yaw_deg: float) -> np.ndarray:
        """(height, width, 3) uint8 image of the posture q (rad, JOINT_NAMES order)."""
        self.adonis.plant.SetPositions(self._plant_context, q)
        query = self.adonis.scene_graph.get_query_output_port().Eval(self._sg_context)
        image = query.RenderColorImage(self._camera, self.adonis.scene_graph.world_frame_id(), self.X_WC(yaw_deg))
        return np.array(image.data)[..., :3].copy()


def filmstrip_poses(log: pd.DataFrame, task: Task) -> list[tuple[str, np.ndarray]]:
    """(title, q) of every performed step in dance order: its middle, its closest approach where two
    bodies came closer than CLOSE_M (titled with the distance; the log's `min_clearance_m`), and its
    end. Steps the run did not perform are left out."""
    windows = subtask_windows(log)
    q_all = log[[f"q_{n}" for n in JOINT_NAMES]].to_numpy(dtype=float)
    time_s = log["time_s"].to_numpy()
    clearance = log["min_clearance_m"].to_numpy() if "min_clearance_m" in log else None
    poses = []
    for s in task.subtasks:
        if s.id not in windows:
            continue
        i0, i1 = windows[s.id]
        middle = (i0 + i1) // 2
        frames = [(middle, f"{s.id} (middle). {s.description}")]
        if clearance is not None:
            closest = i0 + int(np.argmin(clearance[i0:i1 + 1]))
            shown = [time_s[middle], time_s[i1]]
            if clearance[closest] < CLOSE_M and min(abs(time_s[closest] - t) for t in shown) > CLOSEST_APART_S:
                how = (f"{-100 * clearance[closest]:.1f} cm through" if clearance[closest] < 0
                       else f"{100 * clearance[closest]:.1f} cm apart")
                frames.append((closest, f"{s.id} (closest: {how}). {s.description}"))
        frames.append((i1, f"{s.id}. {s.description}"))
        poses += [(title, q_all[i]) for i, title in sorted(frames)]
    return poses


# The filmstrip's layout, pixels: each picture as rendered (drawn 1:1, no resampling), the gap
# between pictures, the band for the whole title, the band above each line of pictures for their
# titles and the band left of each row for its view; at most FRAMES_PER_LINE pictures a line.
PICTURE_PX = (152, 190)  # width, height
GAP_PX = 4
HEADER_PX = 22
TITLE_BAND_PX = 58
VIEW_BAND_PX = 18
FRAMES_PER_LINE = 12
DPI = 80


def write_filmstrip(log: pd.DataFrame, task: Task, path: pathlib.Path, title: str,
                    renderer: PoseRenderer | None = None) -> pathlib.Path:
    """A PNG of the run's poses in lines of FRAMES_PER_LINE, each pose a column titled with its
    step and a row per view: the renders tiled into one image, the titles drawn by matplotlib on a
    transparent layer laid over it (matplotlib drawing the tiled image itself took twice as long)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image
    import matplotlib.pyplot as plt

    renderer = renderer or PoseRenderer(*PICTURE_PX)
    poses = filmstrip_poses(log, task)
    width, height = renderer.size
    step_x, step_y = width + GAP_PX, height + GAP_PX
    line_px = TITLE_BAND_PX + len(VIEWS_DEG) * step_y
    lines = max(1, math.ceil(len(poses) / FRAMES_PER_LINE))
    H, W = HEADER_PX + lines * line_px, VIEW_BAND_PX + min(len(poses), FRAMES_PER_LINE) * step_x
    canvas = np.full((H, W, 3), 255, np.uint8)

    def corner(k: int, row: int) -> tuple[int, int]:
        """(y, x) of pose k's picture in view row `row`."""
        return (HEADER_PX + (k // FRAMES_PER_LINE) * line_px + TITLE_BAND_PX + row * step_y,
                VIEW_BAND_PX + (k % FRAMES_PER_LINE) * step_x)
    for row, yaw in enumerate(VIEWS_DEG.values()):
        for k, (_, q) in enumerate(poses):
            y, x = corner(k, row)
            canvas[y:y + height, x:x + width] = renderer.render(q, yaw)
    fig = plt.figure(figsize=(W / DPI, H / DPI), dpi=DPI)
    fig.patch.set_alpha(0.0)
    fig.text(0.5, 1 - 4 / H, title, ha="center", va="top", fontsize=10)
    for k, (label, _) in enumerate(poses):
        y, x = corner(k, 0)
        fig.text((x + width / 2) / W, 1 - (y - 2) / H, "\n".join(textwrap.wrap(label, 22)), ha="center",
                 va="bottom", fontsize=7)
    for line in range(lines):
        for row, view in enumerate(VIEWS_DEG):
            y, _ = corner(line * FRAMES_PER_LINE, row)
            fig.text(2 / W, 1 - (y + height / 2) / H, view, ha="left", va="center", rotation=90, fontsize=8)
    fig.canvas.draw()
    text = np.asarray(fig.canvas.buffer_rgba())
    plt.close(fig)
    alpha = text[..., 3:] / 255.0
    matplotlib.image.imsave(path, np.round(canvas * (1.0 - alpha) + text[..., :3] * alpha).astype(np.uint8))
    return path
