"""A reference clip laid out for the controllers: one row per 60 Hz control step.

The imitation reward and the residual action both read the reference at the controller's own
clock (control steps since the subtask started), so everything a task needs per step is
precomputed here once, as arrays indexed by that step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenesit.conventions import CONTROL_HZ
from scenesit.motion.clip import ROOT_NQ, ROOT_NV, MotionClip
from scenesit.motion.library import load_clip


@dataclass(frozen=True)
class Reference:
    """A clip sampled at the control rate.

    Attributes:
        name: clip name.
        loop: whether the clip repeats (walk); other clips hold their last frame.
        qpos: (T, 28) float64 frames, MuJoCo qpos layout, clip frame (starts at the origin).
        qvel: (T, 27) float64 velocities, MuJoCo qvel layout.
        joints: (T, 21) joint angles, radians.
        joint_vel: (T, 21) joint velocities, rad/s.
        root_vel_heading: (T, 3) root linear velocity in the heading frame, m/s.
        root_ypr: (T, 3) root yaw, pitch, roll, radians (yaw unwrapped along the clip).
    """

    name: str
    loop: bool
    qpos: np.ndarray
    qvel: np.ndarray
    joints: np.ndarray
    joint_vel: np.ndarray
    root_vel_heading: np.ndarray
    root_ypr: np.ndarray

    @property
    def n_steps(self) -> int:
        """Number of control steps T (rows)."""
        return int(self.qpos.shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first to the last row."""
        return (self.n_steps - 1) / CONTROL_HZ

    def row(self, step: np.ndarray | int) -> np.ndarray:
        """Row indices for control steps since the start: wrapped for a loop, clamped otherwise.

        A looping clip's last row equals its first carried by one cycle, so rows 0..T-2 make the cycle.
        """
        step = np.asarray(step)
        if self.loop:
            return step % (self.n_steps - 1)
        return np.minimum(step, self.n_steps - 1)

    @classmethod
    def from_clip(cls, clip: MotionClip) -> Reference:
        """Lay out ``clip`` at ``CONTROL_HZ`` (resampled if its rate differs)."""
        if abs(clip.fps - CONTROL_HZ) > 1e-9:
            clip = clip.resample(CONTROL_HZ)
        qpos, qvel = clip.qpos.copy(), clip.qvel.copy()
        ypr = yaw_pitch_roll(qpos[:, 3:7])
        ypr[:, 0] = np.unwrap(ypr[:, 0])
        return cls(name=clip.name, loop=clip.loop, qpos=qpos, qvel=qvel, joints=qpos[:, ROOT_NQ:].copy(),
                   joint_vel=qvel[:, ROOT_NV:].copy(),
                   root_vel_heading=to_heading(qvel[:, :3], yaw_pitch_roll(qpos[:, 3:7])[:, 0]),
                   root_ypr=ypr)

    @classmethod
    def load(cls, name: str) -> Reference:
        """The shipped clip ``name`` (``scenesit.motion.CLIP_NAMES``) at the control rate."""
        return cls.from_clip(load_clip(name))


def yaw_pitch_roll(quat: np.ndarray) -> np.ndarray:
    """(..., 3) yaw, pitch, roll (radians) of (..., 4) wxyz quaternions, ``R = Rz(yaw) Ry(pitch) Rx(roll)``.

    The same convention as ``scenesit.control.features``; unnormalised quaternions are fine.
    """
    q = np.asarray(quat, dtype=np.float64)
    w, x, y, z = np.moveaxis(q, -1, 0)
    n2 = w * w + x * x + y * y + z * z
    r00, r10 = 1.0 - 2.0 * (y * y + z * z) / n2, 2.0 * (x * y + w * z) / n2
    r20, r21, r22 = 2.0 * (x * z - w * y) / n2, 2.0 * (y * z + w * x) / n2, 1.0 - 2.0 * (x * x + y * y) / n2
    return np.stack([np.arctan2(r10, r00), np.arctan2(-r20, np.hypot(r00, r10)), np.arctan2(r21, r22)], axis=-1)


def to_heading(vec_world: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """(..., 3) world-frame vectors -> heading frame (linear: rotate by -yaw about Z); ``yaw`` (...)."""
    v = np.asarray(vec_world, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * v[..., 0] + s * v[..., 1], -s * v[..., 0] + c * v[..., 1], v[..., 2]], axis=-1)


def angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angular difference ``a - b`` wrapped to [-pi, pi), radians, elementwise."""
    return (np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi
