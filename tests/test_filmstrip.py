"""The filmstrip renderer puts the body where a pinhole camera model says it is, and the palm pad
tells palm up from palm down."""

import math

import numpy as np
import pandas as pd
import pytest

from adonis_drake.model import JOINT_NAMES, REPO_ROOT, positions_from_mapping
from adonis_drake.reporting.filmstrip import FIELD_OF_VIEW_DEG, VIEWS_DEG, PoseRenderer

WIDTH, HEIGHT = 240, 300


@pytest.fixture(scope="module")
def renderer():
    return PoseRenderer(WIDTH, HEIGHT)


def _pixel(renderer, p_W: np.ndarray, yaw_deg: float) -> tuple[int, int]:
    """(row, column) of a world point by the pinhole model, from the camera pose and field of view."""
    p_C = renderer.X_WC(yaw_deg).inverse().multiply(p_W)
    focal = HEIGHT / 2 / math.tan(math.radians(FIELD_OF_VIEW_DEG) / 2)
    return int(round(focal * p_C[1] / p_C[2] + HEIGHT / 2 - 0.5)), int(round(focal * p_C[0] / p_C[2] + WIDTH / 2 - 0.5))


@pytest.mark.parametrize("view", list(VIEWS_DEG))
def test_the_body_is_rendered_where_the_camera_model_puts_it(renderer, view):
    yaw = VIEWS_DEG[view]
    image = renderer.render(np.zeros(20), yaw)
    background = image[0, 0]
    assert np.all(image[0, -1] == background)
    context = renderer.adonis.plant.CreateDefaultContext()
    plant = renderer.adonis.plant
    for body, offset in (("head", [0, 0, 0.10]), ("torso", [0, 0, 0.19]), ("pelvis", [0, -0.09, -0.25])):
        p_W = plant.GetBodyByName(body).body_frame().CalcPoseInWorld(context).multiply(np.array(offset))
        row, col = _pixel(renderer, p_W, yaw)
        assert np.any(image[row, col] != background), (body, row, col)
    row, col = _pixel(renderer, np.array([0.0, 0.45, 1.75]), yaw)  # beside the head, in the air
    assert np.all(image[row, col] == background)


def test_the_palm_side_of_the_hand_is_visible(renderer):
    """The red palm pad: with the hanging left forearm turned palm forward, the front view shows
    red where the hand is; turned palm backward, it shows none."""
    red = []
    for pronation in (-80.0, 80.0):
        image = renderer.render(positions_from_mapping({"left_wrist_pronation": pronation}, degrees=True), 0.0)
        red.append(int(np.sum((image[..., 0] > 150) & (image[..., 1] < 100) & (image[..., 2] < 100))))
    assert max(red) > 200 and min(red) < max(red) / 10, red  # the turned-away pad shows an edge at most


def test_the_frames_are_each_steps_middle_and_end_and_a_close_approach():
    """Frames from the dance, not from the Macarena: every performed step's middle and end, in time
    order with its closest approach where two bodies came within 4 mm (not when that is at the
    middle or the end already shown); a step not performed is left out."""
    from adonis_drake.reporting.filmstrip import filmstrip_poses
    from adonis_drake.tasks import load_task

    task = load_task(REPO_ROOT / "tasks" / "wave_hello.yaml")  # three steps
    first, second, third = (s.id for s in task.subtasks)
    t = np.arange(0.0, 3.0, 0.001)
    subtask = np.where(t < 0.25, 0, np.where(t < 1.25, first, np.where(t < 2.5, second, 0)))  # the third not done
    clearance = np.full(len(t), 0.05)
    clearance[np.argmin(abs(t - 0.4))] = -0.02  # into the body early in the first step
    clearance[np.argmin(abs(t - 1.87))] = 0.003  # close, but at the second step's middle: shown already
    log = pd.DataFrame({"time_s": t, "subtask": subtask, "min_clearance_m": clearance,
                        **{f"q_{n}": t for n in JOINT_NAMES}})  # q = t: a frame's q tells its time
    frames = [(title.split(".")[0], q[0]) for title, q in filmstrip_poses(log, task)]
    middle_1, middle_2 = t[(250 + 1250) // 2], t[(1250 + 2500) // 2]
    assert frames == [(f"{first} (closest: 2", pytest.approx(0.4)),
                      (f"{first} (middle)", pytest.approx(middle_1)),
                      (f"{first}", pytest.approx(1.25)),
                      (f"{second} (middle)", pytest.approx(middle_2)),
                      (f"{second}", pytest.approx(2.5))]
