"""Resampling a trajectory to the video clock; pelvis tracks for the camera."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.render.timeline import action_extent, frame_times, resample
from scenesit.schema import Trajectory


def test_frame_times_cover_the_trajectory():
    traj = Trajectory(qpos=np.zeros((61, 1)), time=np.linspace(0, 1, 61), fps=60)
    assert len(frame_times(traj, 30)) == 31
    assert len(frame_times(traj, 24)) == 25
    with pytest.raises(InputError, match="fps should be positive"):
        frame_times(traj, 0)


def test_resample_interpolates_positions_and_quaternions(person_model):
    q0, q1 = person_model.qpos0.copy(), person_model.qpos0.copy()
    q1[0] = 2.0
    half = np.pi / 2  # 90 degrees about z at the end; given as -q to test the short arc
    q1[3:7] = -np.array([np.cos(half / 2), 0, 0, np.sin(half / 2)])
    traj = Trajectory(qpos=np.stack([q0, q1]), time=np.array([0.0, 1.0]), fps=1.0)
    qpos, times = resample(traj, person_model, 4)
    assert qpos.shape == (5, person_model.nq) and np.allclose(times, [0, 0.25, 0.5, 0.75, 1.0])
    assert np.allclose(qpos[:, 0], [0, 0.5, 1.0, 1.5, 2.0])
    assert np.allclose(np.linalg.norm(qpos[:, 3:7], axis=1), 1.0)
    mid = qpos[2, 3:7] * np.sign(qpos[2, 3])
    assert np.allclose(mid, [np.cos(np.pi / 8), 0, 0, np.sin(np.pi / 8)], atol=1e-9)


def test_resample_rejects_other_model(person_model):
    traj = Trajectory(qpos=np.zeros((3, person_model.nq + 2)), time=np.arange(3.0), fps=1)
    with pytest.raises(InputError, match="another scene"):
        resample(traj, person_model, 30)


def test_action_extent_tracks_the_pelvis(person_model):
    q = np.tile(person_model.qpos0, (3, 1))
    q[:, 0] = [0.0, 1.0, 2.0]
    ext = action_extent(person_model, q)
    assert np.allclose(ext.pelvis, [[0, 0, 1], [1, 0, 1], [2, 0, 1]])
    empty = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom type='plane' size='1 1 1'/></worldbody></mujoco>")
    assert action_extent(empty, np.zeros((4, 0))).pelvis.shape == (0, 3)
