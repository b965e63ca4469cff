"""Video of runs: one or several side by side, in sync and in real time, each captioned with its
name and the step it dances, rendered headless by Drake's `RenderEngineVtk` (the filmstrip's
renderer, front view) and encoded as H.264 MP4 by the ffmpeg that imageio-ffmpeg ships in its
wheel (no system package)."""

from __future__ import annotations

import pathlib
import textwrap

import numpy as np
import pandas as pd

from adonis_drake.model import JOINT_NAMES
from adonis_drake.reporting.filmstrip import VIEWS_DEG, PoseRenderer
from adonis_drake.tasks import Task

FPS = 30
PICTURE_PX = (240, 300)  # width, height of each run's picture (even: H.264's 4:2:0 needs even sizes)
CAPTION_PX = 36  # the band above each picture for the run's name and its step


def step_caption(subtask: int, task: Task) -> str:
    """What a run is doing: its step's id and description, or the rest before and after the dance."""
    steps = {s.id: s for s in task.subtasks}
    if subtask in steps:
        return f"{subtask}. {steps[subtask].description}"
    return "at rest"


def write_video(runs: list[tuple[str, pd.DataFrame, Task]], path: pathlib.Path, *, fps: float = FPS,
                renderer: PoseRenderer | None = None) -> int:
    """Writes the MP4 of `runs` ((name, logged frame, dance) each) side by side, one frame every
    1 / fps s of simulated time from 0 to the longest run's end (a run that ended shows its last
    posture); returns the number of frames."""
    import imageio_ffmpeg
    from PIL import Image, ImageDraw, ImageFont

    renderer = renderer or PoseRenderer(*PICTURE_PX)
    width, height = renderer.size
    yaw = VIEWS_DEG["front"]
    columns = [f"q_{n}" for n in JOINT_NAMES]
    logs = [(name, log["time_s"].to_numpy(), log[columns].to_numpy(dtype=float), log["subtask"].to_numpy(), task)
            for name, log, task in runs]
    times = np.arange(0.0, max(t[-1] for _, t, *_ in logs) + 1e-9, 1.0 / fps)
    size = (width * len(runs), CAPTION_PX + height)
    writer = imageio_ffmpeg.write_frames(str(path), size, fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=2)
    writer.send(None)  # starts ffmpeg
    font = ImageFont.load_default(size=12)
    try:
        for t in times:
            canvas = np.full((size[1], size[0], 3), 255, np.uint8)
            captions = []
            for k, (name, time_s, q, subtask, task) in enumerate(logs):
                i = min(int(np.searchsorted(time_s, t)), len(time_s) - 1)
                canvas[CAPTION_PX:, k * width:(k + 1) * width] = renderer.render(q[i], yaw)
                captions.append((k * width, name, step_caption(int(subtask[i]), task)))
            image = Image.fromarray(canvas)
            draw = ImageDraw.Draw(image)
            for x, name, caption in captions:
                draw.text((x + 4, 2), f"{name}  {t:5.2f} s", fill=(0, 0, 0), font=font)
                draw.text((x + 4, 18), textwrap.shorten(caption, 38, placeholder=" ..."), fill=(60, 60, 60),
                          font=font)
            writer.send(np.asarray(image).tobytes())
    finally:
        writer.close()
    return len(times)
