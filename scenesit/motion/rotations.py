"""Quaternion and rotation helpers (wxyz, as MuJoCo stores them), vectorised over leading axes.

scipy's ``Rotation`` uses xyzw; the conversions here are the boundary.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from scenesit.conventions import yaw_quat  # noqa: F401  (part of this module's toolkit)

_AXES = "xyz"


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of (..., 4) wxyz quaternions."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion), (..., 4) wxyz."""
    q = np.asarray(q, dtype=np.float64)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """(..., 4) wxyz -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, dtype=np.float64)
    return Rotation.from_quat(q.reshape(-1, 4)[:, [1, 2, 3, 0]]).as_matrix().reshape(q.shape[:-1] + (3, 3))


def mat_to_quat(m: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 4) wxyz with w >= 0."""
    m = np.asarray(m, dtype=np.float64)
    q = Rotation.from_matrix(m.reshape(-1, 3, 3)).as_quat()[:, [3, 0, 1, 2]]
    q *= np.where(q[:, :1] < 0, -1.0, 1.0)
    return q.reshape(m.shape[:-2] + (4,))


def heading(q: np.ndarray) -> np.ndarray:
    """Yaw (radians) of the body +X axis projected on the floor, for (..., 4) wxyz."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def tilt(q: np.ndarray) -> np.ndarray:
    """Angle (radians) between the body +Z axis and world up, for (..., 4) wxyz."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.arccos(np.clip(1 - 2 * (x * x + y * y), -1.0, 1.0))


def quat_slerp(a: np.ndarray, b: np.ndarray, u: np.ndarray | float) -> np.ndarray:
    """Spherical interpolation between (..., 4) wxyz quaternions, ``u`` in [0, 1]."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0, -b, b)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    small = theta < 1e-8
    sin_t = np.where(small, 1.0, np.sin(theta))
    wa = np.where(small, 1 - u, np.sin((1 - u) * theta) / sin_t)
    wb = np.where(small, u, np.sin(u * theta) / sin_t)
    out = wa * a + wb * b
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """(..., 4) wxyz -> (..., 3) rotation vectors (axis * angle, radians), shortest arc."""
    q = np.asarray(q, dtype=np.float64)
    q = np.where(q[..., :1] < 0, -q, q)
    s = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2 * np.arctan2(s, q[..., :1])
    scale = np.where(s < 1e-12, 2.0, angle / np.where(s < 1e-12, 1.0, s))
    return q[..., 1:] * scale


def axis_rotation(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """(..., 3, 3) rotation by ``angle`` radians about the unit ``axis`` (3,)."""
    axis = np.asarray(axis, dtype=np.float64)
    rv = np.asarray(angle, dtype=np.float64)[..., None] * axis
    return Rotation.from_rotvec(rv.reshape(-1, 3)).as_matrix().reshape(rv.shape[:-1] + (3, 3))


def decompose(m: np.ndarray, axes: list[np.ndarray], ranges: list[tuple[float, float]] | None = None) -> np.ndarray:
    """Angles of ``m = R(a1, t1) R(a2, t2) ...`` for 1-3 signed unit coordinate axes (intrinsic).

    Axes not given are completed to a full Euler sequence and their angles dropped, so a
    rotation the joint cannot make is projected onto the ones it can. Of the two Euler
    solutions, each frame takes the one with the smaller dropped angles and the smaller
    excursion outside ``ranges`` (so a hip flexed past 90 degrees stays a flexed hip).

    Args:
        m: (..., 3, 3) rotation matrices, in the joint's parent-side frame.
        axes: 1-3 (3,) unit vectors along +-x, +-y or +-z, in application order.
        ranges: per axis (lo, hi) radians, preferred limits of the signed angles.

    Returns:
        (..., len(axes)) float64 angles, radians.
    """
    import warnings
    idx, signs = [], []
    for a in axes:
        k = int(np.argmax(np.abs(a)))
        idx.append(k)
        signs.append(float(np.sign(a[k])))
    if len(set(idx)) != len(idx):
        raise ValueError(f"`axes` should be distinct coordinate axes: got {axes!r}")
    seq = "".join(_AXES[k].upper() for k in idx + [k for k in range(3) if k not in idx])
    m = np.asarray(m, dtype=np.float64)
    flat = m.reshape(-1, 3, 3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: scipy still returns a valid solution
        first = Rotation.from_matrix(flat).as_euler(seq)
    # The other Tait-Bryan solution: (a + pi, pi - b, c + pi).
    second = np.angle(np.exp(1j * (np.array([np.pi, np.pi, np.pi]) + first * np.array([1.0, -1.0, 1.0]))))
    n = len(axes)
    lo = np.array([r[0] for r in ranges]) if ranges is not None else np.full(n, -np.inf)
    hi = np.array([r[1] for r in ranges]) if ranges is not None else np.full(n, np.inf)

    def cost(sol: np.ndarray) -> np.ndarray:
        used = sol[:, :n] * np.array(signs)
        outside = np.clip(lo - used, 0, None) + np.clip(used - hi, 0, None)
        return np.abs(sol[:, n:]).sum(axis=1) + outside.sum(axis=1) + 1e-9 * np.abs(sol).sum(axis=1)

    pick = cost(second) < cost(first)
    angles = np.where(pick[:, None], second, first)
    out = angles[:, :n] * np.array(signs)
    return out.reshape(m.shape[:-2] + (n,))
