"""`adonis-drake video`: runs side by side, in sync and in real time, captioned with their steps,
as an H.264 MP4 that ffmpeg (imageio-ffmpeg's own) reads back."""

import imageio_ffmpeg
import numpy as np

from adonis_drake.app.cli import main
from adonis_drake.model import REPO_ROOT
from adonis_drake.reporting.video import CAPTION_PX, PICTURE_PX


def test_a_run_twice_side_by_side_is_one_frame_per_tick_and_the_halves_agree(tmp_path, capsys):
    """The tutorial's dance under joint torque, shown twice at 10 fps: as many frames as ticks of
    0.1 s from 0 to the run's end, each of the two pictures' width, the two halves the same posture
    at every frame (in sync), the body moving between frames and the captions drawn."""
    run = tmp_path / "run"
    assert main(["run", str(REPO_ROOT / "scenarios" / "macarena_joint_torque.yaml"), "--task",
                 str(REPO_ROOT / "tasks" / "wave_hello.yaml"), "--out", str(run)]) == 0
    out = tmp_path / "side_by_side.mp4"
    assert main(["video", str(run), str(run), "--out", str(out), "--fps", "10"]) == 0
    import pandas as pd

    end = pd.read_parquet(run / "log.parquet")["time_s"].iloc[-1]
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["size"] == (2 * PICTURE_PX[0], CAPTION_PX + PICTURE_PX[1]) and meta["fps"] == 10.0
    width, height = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(height, width, 3).astype(int) for f in reader]
    assert len(frames) == len(np.arange(0.0, end + 1e-9, 0.1))
    half = width // 2
    for frame in frames:  # the same run on both sides: the same picture (up to the encoder's error)
        assert np.abs(frame[CAPTION_PX:, :half] - frame[CAPTION_PX:, half:]).mean() < 2.0
    assert np.abs(frames[10][CAPTION_PX:] - frames[20][CAPTION_PX:]).mean() > 1.0  # it moves
    assert (frames[10][:CAPTION_PX] < 128).any()  # captions
    assert f"wrote {out} ({len(frames)} frames at 10 fps)" in capsys.readouterr().out
