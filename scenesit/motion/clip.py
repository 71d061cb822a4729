"""``MotionClip``: a reference motion of one humanoid in MuJoCo's qpos layout.

Layout of one frame (``qpos``, 7 + J values; J = 21 for our humanoid):

=========  =====  ======================================================
slice      size   meaning
=========  =====  ======================================================
0:3        3      root (pelvis) position, world frame, metres
3:7        4      root orientation, unit quaternion wxyz, world frame
7:7+J      J      joint angles, radians, in ``joint_names`` order
=========  =====  ======================================================

Velocities (``qvel``, 6 + J values) follow MuJoCo's free-joint convention: root linear
velocity in the world frame (m/s), root angular velocity in the *body* frame (rad/s), then
joint velocities (rad/s).

A looping clip's last frame is its first frame carried forward by the cycle offset (a planar
rigid motion: translation in xy and a turn about +Z), so sampling past the end continues the
motion seamlessly.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.motion.rotations import heading, quat_conj, quat_mul, quat_slerp, quat_to_rotvec, yaw_quat

ROOT_NQ = 7
"""qpos entries of the free root joint."""
ROOT_NV = 6
"""qvel entries of the free root joint."""


@dataclass(frozen=True)
class MotionClip:
    """A reference motion sampled at a fixed rate.

    Attributes:
        name: clip name (e.g. "walk").
        fps: frames per second, > 0.
        joint_names: (J,) joint names, in qpos order.
        qpos: (T, 7 + J) float64 frames (layout in the module docstring); T >= 2.
        loop: whether the clip repeats (last frame = first frame moved by ``cycle_offset``).
        qvel: (T, 6 + J) float64 velocities; finite differences of ``qpos`` when not given.
    """

    name: str
    fps: float
    joint_names: tuple[str, ...]
    qpos: np.ndarray
    loop: bool = False
    qvel: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        qpos = np.ascontiguousarray(self.qpos, dtype=np.float64)
        nj = len(self.joint_names)
        if qpos.ndim != 2 or qpos.shape[1] != ROOT_NQ + nj or qpos.shape[0] < 2:
            raise InputError(f"clip `qpos` should be (T >= 2, {ROOT_NQ + nj}) for {nj} joints: got {qpos.shape}")
        if not np.all(np.isfinite(qpos)) or not self.fps > 0:
            raise InputError(f"clip {self.name!r} holds non-finite values or fps {self.fps!r} <= 0")
        qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
        object.__setattr__(self, "qpos", qpos)
        if self.qvel is None:
            object.__setattr__(self, "qvel", finite_difference_velocities(self))
        else:
            qvel = np.ascontiguousarray(self.qvel, dtype=np.float64)
            if qvel.shape != (qpos.shape[0], ROOT_NV + nj):
                raise InputError(f"clip `qvel` should be {(qpos.shape[0], ROOT_NV + nj)}: got {qvel.shape}")
            object.__setattr__(self, "qvel", qvel)

    @property
    def n_frames(self) -> int:
        """Number of frames T."""
        return int(self.qpos.shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first to the last frame."""
        return (self.n_frames - 1) / self.fps

    @property
    def times(self) -> np.ndarray:
        """(T,) float64 frame times, seconds from 0."""
        return np.arange(self.n_frames) / self.fps

    @property
    def joints(self) -> np.ndarray:
        """(T, J) joint angles, radians (a view)."""
        return self.qpos[:, ROOT_NQ:]

    def cycle_offset(self) -> tuple[np.ndarray, float]:
        """The planar motion that carries the first frame's root onto the last frame's.

        Returns:
            (translation (2,) world xy metres, yaw radians) with
            ``p_last_xy = R(yaw) p_first_xy + translation``.
        """
        dyaw = float(heading(self.qpos[-1, 3:7]) - heading(self.qpos[0, 3:7]))
        c, s = np.cos(dyaw), np.sin(dyaw)
        rot = np.array([[c, -s], [s, c]])
        return self.qpos[-1, :2] - rot @ self.qpos[0, :2], dyaw

    def sample(self, t: float) -> np.ndarray:
        """The pose at time ``t`` seconds: (7 + J,) qpos.

        Joints and position interpolate linearly, the quaternion by slerp. A looping clip
        continues past its end (and before its start) by whole cycles; others hold their ends.
        """
        return _sample(self, float(t), self.qpos, is_velocity=False)

    def sample_qvel(self, t: float) -> np.ndarray:
        """The velocity at time ``t`` seconds: (6 + J,) qvel (root linear velocity rotated with the cycle)."""
        return _sample(self, float(t), self.qvel, is_velocity=True)

    def resample(self, fps: float) -> "MotionClip":
        """The same motion at another frame rate (its duration rounded to whole frames)."""
        n = max(2, int(round(self.duration * fps)) + 1)
        qpos = np.stack([self.sample(i / fps) for i in range(n)])
        return MotionClip(self.name, fps, self.joint_names, qpos, loop=self.loop)

    def mirror(self, table: dict[str, tuple[str, float]] | None = None, *, name: str | None = None) -> "MotionClip":
        """Left <-> right reflection through the world XZ plane (y -> -y).

        Args:
            table: joint name -> (mirrored joint name, sign); default our humanoid's ``MIRROR``.
            name: the mirrored clip's name (default: "left" and "right" swapped in ``name``).

        Returns:
            The mirrored clip; ``clip.mirror().mirror()`` equals ``clip`` exactly.
        """
        if table is None:
            from scenesit.sim.humanoid_constants import MIRROR as table
        index = {n: i for i, n in enumerate(self.joint_names)}
        missing = [n for n in self.joint_names if n not in table or table[n][0] not in index]
        if missing:
            raise InputError(f"mirror table has no partner for joints {missing}")
        qpos = np.empty_like(self.qpos)
        qvel = np.empty_like(self.qvel)
        qpos[:, :3] = self.qpos[:, :3] * [1.0, -1.0, 1.0]
        qpos[:, 3:7] = self.qpos[:, 3:7] * [1.0, -1.0, 1.0, -1.0]
        qvel[:, :3] = self.qvel[:, :3] * [1.0, -1.0, 1.0]
        # Angular velocity is a pseudovector: under y -> -y it maps to (-wx, wy, -wz), in any frame.
        qvel[:, 3:6] = self.qvel[:, 3:6] * [-1.0, 1.0, -1.0]
        for n, i in index.items():
            partner, sign = table[n]
            qpos[:, ROOT_NQ + index[partner]] = sign * self.qpos[:, ROOT_NQ + i]
            qvel[:, ROOT_NV + index[partner]] = sign * self.qvel[:, ROOT_NV + i]
        if name is None:
            name = self.name.replace("left", "\0").replace("right", "left").replace("\0", "right")
        return MotionClip(name, self.fps, self.joint_names, qpos, loop=self.loop, qvel=qvel)

    def save(self, path: str | os.PathLike) -> None:
        """Write the clip to an npz file atomically."""
        from scenesit.atomic import atomic_path
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            np.savez_compressed(f, name=self.name, fps=np.float64(self.fps), joint_names=np.array(self.joint_names),
                                qpos=self.qpos, qvel=self.qvel, loop=np.bool_(self.loop))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "MotionClip":
        """Read a clip written by ``save``.

        Raises:
            InputError: missing file or fields.
        """
        try:
            with np.load(Path(path)) as z:
                return cls(name=str(z["name"]), fps=float(z["fps"]), joint_names=tuple(str(n) for n in z["joint_names"]),
                           qpos=z["qpos"], loop=bool(z["loop"]), qvel=z["qvel"])
        except FileNotFoundError as exc:
            raise InputError(f"clip file not found: {path}") from exc
        except (KeyError, ValueError, OSError) as exc:
            raise InputError(f"{path} is not a motion clip npz: {exc}") from exc


def concatenate(clips: list[MotionClip], name: str, blend_s: float = 0.25) -> MotionClip:
    """One clip playing ``clips`` in turn (same rate and joints), each placed where the one before ends.

    Each clip after the first is moved by the planar rigid motion that carries its first root (xy,
    heading) onto the previous clip's last, and its first ``blend_s`` seconds take up the difference
    in joint angles and root height smoothly (the offset fades linearly to zero), so the joins have no
    jump. The first frame of each later clip is dropped (it repeats the previous last frame).

    Raises:
        InputError: no clips, or clips with different rates or joints.
    """
    if not clips or any(c.fps != clips[0].fps or c.joint_names != clips[0].joint_names for c in clips):
        raise InputError("concatenate needs one or more clips at one frame rate with the same joints")
    out = [clips[0].qpos]
    n_blend = max(1, int(round(blend_s * clips[0].fps)))
    for clip in clips[1:]:
        last, q = out[-1][-1], clip.qpos.copy()
        dyaw = float(heading(last[3:7]) - heading(q[0, 3:7]))
        c, s = np.cos(dyaw), np.sin(dyaw)
        xy = q[:, :2] - q[0, :2]
        q[:, :2] = last[:2] + xy @ np.array([[c, s], [-s, c]])
        q[:, 3:7] = quat_mul(yaw_quat(dyaw), q[:, 3:7])
        fade = np.clip(1.0 - np.arange(len(q)) / n_blend, 0.0, 1.0)[:, None]
        q[:, 2:3] += fade * (last[2] - q[0, 2])
        q[:, ROOT_NQ:] += fade * (last[ROOT_NQ:] - q[0, ROOT_NQ:])
        out.append(q[1:])
    return MotionClip(name, clips[0].fps, clips[0].joint_names, np.concatenate(out))


def _apply_cycles(clip: MotionClip, frame: np.ndarray, k: int, is_velocity: bool) -> np.ndarray:
    """Carry a qpos (or qvel) frame ``k`` whole cycles forward (k < 0: backward)."""
    if k == 0:
        return frame
    trans, dyaw = clip.cycle_offset()
    out = frame.copy()
    c, s = np.cos(dyaw), np.sin(dyaw)
    rot = np.array([[c, -s], [s, c]])
    step = np.linalg.inv(rot) if k < 0 else rot
    for _ in range(abs(k)):
        if is_velocity:
            out[:2] = step @ out[:2]  # world-frame linear velocity turns; body-frame angular does not
        elif k > 0:
            out[:2] = rot @ out[:2] + trans
            out[3:7] = quat_mul(yaw_quat(dyaw), out[3:7])
        else:
            out[:2] = step @ (out[:2] - trans)
            out[3:7] = quat_mul(yaw_quat(-dyaw), out[3:7])
    return out


def _sample(clip: MotionClip, t: float, table: np.ndarray, is_velocity: bool) -> np.ndarray:
    k = 0
    if clip.loop:
        k = int(np.floor(t / clip.duration))
        t -= k * clip.duration
    t = min(max(t, 0.0), clip.duration)
    x = t * clip.fps
    i = min(int(np.floor(x)), clip.n_frames - 2)
    u = x - i
    out = (1 - u) * table[i] + u * table[i + 1]
    if not is_velocity:
        out[3:7] = quat_slerp(table[i, 3:7], table[i + 1, 3:7], u)
    return _apply_cycles(clip, out, k, is_velocity)


def finite_difference_velocities(clip: MotionClip) -> np.ndarray:
    """Central-difference velocities of a clip's frames, MuJoCo qvel layout.

    Ends use one-sided differences, except for a looping clip whose neighbours past either
    end come from the next (previous) cycle.

    Returns:
        (T, 6 + J) float64: root linear velocity (world, m/s), root angular velocity (body
        frame, rad/s), joint velocities (rad/s).
    """
    qpos = clip.qpos
    if clip.loop:
        before = _apply_cycles(clip, qpos[-2], -1, False)
        after = _apply_cycles(clip, qpos[1], 1, False)
    else:
        before, after = 2 * qpos[0] - qpos[1], 2 * qpos[-1] - qpos[-2]
        before[3:7], after[3:7] = qpos[0, 3:7], qpos[-1, 3:7]
    ext = np.vstack([before, qpos, after])
    dt = 1.0 / clip.fps
    prev, nxt = ext[:-2].copy(), ext[2:].copy()
    span = np.full(len(qpos), 2 * dt)
    if not clip.loop:  # one-sided at the ends: the quaternion holds at the extrapolated neighbour
        prev[0], nxt[-1] = qpos[0], qpos[-1]
        span[0] = span[-1] = dt
    qvel = np.empty((len(qpos), ROOT_NV + qpos.shape[1] - ROOT_NQ))
    qvel[:, :3] = (nxt[:, :3] - prev[:, :3]) / span[:, None]
    qvel[:, ROOT_NV:] = (nxt[:, ROOT_NQ:] - prev[:, ROOT_NQ:]) / span[:, None]
    # Body-frame angular velocity: rotation from prev to next, seen in the body frame.
    qvel[:, 3:6] = quat_to_rotvec(quat_mul(quat_conj(prev[:, 3:7]), nxt[:, 3:7])) / span[:, None]
    return qvel
