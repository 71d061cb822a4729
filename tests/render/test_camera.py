"""Camera matrices, auto framing and camera paths."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.render.camera import ActionExtent, Camera, camera_path, frame_action


def _project(cam: Camera, points: np.ndarray, aspect: float) -> np.ndarray:
    clip = np.c_[points, np.ones(len(points))] @ (cam.projection_matrix(aspect, 0.1, 100) @ cam.view_matrix()).T
    return clip[:, :3] / clip[:, 3:]


def test_view_matrix_puts_target_ahead_on_the_axis():
    cam = Camera(eye=(1, 2, 3), target=(4, -1, 0.5))
    v = cam.view_matrix()
    t = v @ np.array([4, -1, 0.5, 1])
    assert np.allclose(t[:2], 0, atol=1e-12) and t[2] < 0
    assert np.allclose(v[:3, :3] @ v[:3, :3].T, np.eye(3))
    # Straight down still gives a valid (orthonormal) view.
    down = Camera(eye=(0, 0, 5), target=(0, 0, 0)).view_matrix()
    assert np.allclose(down[:3, :3] @ down[:3, :3].T, np.eye(3))


def test_bad_cameras_rejected():
    with pytest.raises(InputError, match="should differ"):
        Camera(eye=(1, 1, 1), target=(1, 1, 1))
    with pytest.raises(InputError, match="fovy"):
        Camera(eye=(0, 0, 1), target=(1, 1, 1), fovy=0)


@pytest.mark.parametrize("aspect", [4 / 3, 9 / 16])
def test_frame_action_keeps_the_whole_action_in_view(aspect):
    pelvis = np.c_[np.linspace(-2, 3, 20), np.linspace(1, -1, 20), np.full(20, 0.9)]
    seats = np.array([[3.0, -1.0, 0.45], [-1.0, 2.5, 0.45]])
    cam = frame_action(ActionExtent(pelvis, seats, np.array([0, 1.0, 0])), aspect)
    heads = pelvis + [0, 0, 0.9]
    ndc = _project(cam, np.concatenate([pelvis, heads, seats]), aspect)
    assert np.all(np.abs(ndc[:, :2]) < 1.0)
    assert np.abs(ndc[:, :2]).max() > 0.5  # and it is not needlessly far away


def test_paths_orbit_and_follow():
    pelvis = np.c_[np.linspace(0, 1.2, 30), np.zeros(30), np.full(30, 0.9)]  # walking at 1.2 m/s
    ext = ActionExtent(pelvis, pelvis)
    orbit = camera_path("orbit", 30, ext, 1.5, 30)
    r = [np.linalg.norm(np.subtract(c.eye, c.target)[:2]) for c in orbit]
    assert len(orbit) == 30 and np.ptp(r) < 1e-9 and len({c.eye for c in orbit}) == 30
    follow = camera_path("follow", 30, ext, 1.5, 30)
    xs = [c.target[0] for c in follow]
    assert np.all(np.diff(xs) > 0) and 0.8 < xs[-1] < 1.2  # lags a little, moves with the pelvis
    fixed = camera_path("fixed", 5, ext, 1.5, 30, eye=(9, 9, 9), target=(1, 1, 1))
    assert fixed[0].eye == (9, 9, 9) and fixed[4].target == (1, 1, 1)
    with pytest.raises(InputError, match="auto, fixed, orbit, follow"):
        camera_path("drone", 5, ext, 1.5, 30)
    with pytest.raises(InputError, match="needs a humanoid"):
        camera_path("follow", 5, ActionExtent(np.zeros((0, 3)), np.zeros((0, 3))), 1.5, 30)
