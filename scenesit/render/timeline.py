"""A trajectory on the video's clock: resampling by time, and what the camera must follow.

``resample`` turns a ``Trajectory`` (any fps) into one qpos per video frame, interpolating
positions linearly and quaternions (free and ball joints) by normalised lerp on the short
arc. ``action_extent`` runs kinematics on those frames to find the humanoids' pelvis track.
"""
from __future__ import annotations

import mujoco
import numpy as np

from scenesit.errors import InputError
from scenesit.render.camera import ActionExtent
from scenesit.schema import Seat, Trajectory

PELVIS_SUFFIX = "pelvis"
"""Bodies whose name ends with this are humanoid roots (e.g. ``h0_pelvis``)."""


def frame_times(traj: Trajectory, fps: float) -> np.ndarray:
    """(F,) float64 seconds: the video frame times, every 1/fps from the trajectory's start to its end."""
    if not fps > 0:
        raise InputError(f"video fps should be positive: got {fps}")
    t0, t1 = float(traj.time[0]), float(traj.time[-1])
    n = int(np.floor((t1 - t0) * fps + 1e-6)) + 1
    return t0 + np.arange(n) / fps


def quaternion_slices(model: mujoco.MjModel) -> list[slice]:
    """The qpos slices that hold unit quaternions (free-joint orientations, ball joints)."""
    out = []
    for j in range(model.njnt):
        adr = int(model.jnt_qposadr[j])
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
            out.append(slice(adr + 3, adr + 7))
        elif model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL:
            out.append(slice(adr, adr + 4))
    return out


def resample(traj: Trajectory, model: mujoco.MjModel, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """The trajectory at the video's frame times.

    Args:
        traj: the recorded motion.
        model: the model it was recorded in (checked: ``traj.check_model(model.nq)``).
        fps: video frames per second.

    Returns:
        qpos (F, nq) float64 and times (F,) float64 seconds.

    Raises:
        InputError: the trajectory does not fit the model, or its time does not increase.
    """
    traj.check_model(model.nq)
    if len(traj.time) > 1 and np.any(np.diff(traj.time) <= 0):
        raise InputError("trajectory `time` should increase strictly from frame to frame")
    times = frame_times(traj, fps)
    if len(traj.time) == 1:
        return np.repeat(traj.qpos, len(times), axis=0), times
    hi = np.clip(np.searchsorted(traj.time, times, side="right"), 1, len(traj.time) - 1)
    lo = hi - 1
    w = np.clip((times - traj.time[lo]) / (traj.time[hi] - traj.time[lo]), 0.0, 1.0)[:, None]
    a, b = traj.qpos[lo], traj.qpos[hi].copy()
    slices = quaternion_slices(model)
    for s in slices:  # the short arc: q and -q are the same rotation
        flip = np.sum(a[:, s] * b[:, s], axis=1) < 0
        b[flip, s] *= -1
    qpos = (1 - w) * a + w * b
    for s in slices:
        qpos[:, s] /= np.maximum(np.linalg.norm(qpos[:, s], axis=1, keepdims=True), 1e-12)
    return qpos, times


def pelvis_bodies(model: mujoco.MjModel) -> list[int]:
    """Ids of bodies whose name ends with ``PELVIS_SUFFIX``, in model order."""
    return [b for b in range(model.nbody) if model.body(b).name.endswith(PELVIS_SUFFIX)]


def action_extent(model: mujoco.MjModel, qpos: np.ndarray, seats: list[Seat] = ()) -> ActionExtent:
    """What the camera should show: pelvis tracks over ``qpos`` frames, and the seats.

    Args:
        model: the model.
        qpos: (F, nq) float64 frames.
        seats: seats of the scene (world frame).
    """
    data = mujoco.MjData(model)
    bodies = pelvis_bodies(model)
    tracks = np.zeros((len(qpos), len(bodies), 3))
    if bodies:
        for k, q in enumerate(qpos):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            tracks[k] = data.xpos[bodies]
    seat_pts = np.array([s.center for s in seats]).reshape(-1, 3)
    forward = np.mean([s.forward for s in seats], axis=0) if seats else np.zeros(3)
    first = tracks[:, 0] if bodies else np.zeros((0, 3))
    return ActionExtent(pelvis=first, points=np.concatenate([tracks.reshape(-1, 3), seat_pts]),
                        seat_forward=forward)
