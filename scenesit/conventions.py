"""Package-wide conventions, in one place.

- Units: SI. Lengths in metres, angles in radians (degrees only where a name says ``_deg``),
  time in seconds, mass in kilograms.
- World frame: +Z up, the floor is the plane z = 0. Every stage after ``reconstruct`` works
  in it.
- Humanoid heading frame: origin under the pelvis on the floor, +X the pelvis's facing
  direction projected on the floor, +Z up.
- Quaternions: (w, x, y, z), as MuJoCo stores them (scipy's ``Rotation`` uses x, y, z, w:
  convert at the boundary).
- Transforms: 4x4 homogeneous float64 matrices, affine, applied to column vectors:
  ``p_world = T[:3, :3] @ p_input + T[:3, 3]``.
- Physics runs at 240 Hz, subtask controllers at 60 Hz, the meta controller at 2 Hz.
"""
from __future__ import annotations

import numpy as np

UP = np.array([0.0, 0.0, 1.0])
"""(3,) float64: the world up axis."""

PHYSICS_HZ = 240
CONTROL_HZ = 60
META_HZ = 2
SIM_DT = 1.0 / PHYSICS_HZ
"""Physics timestep, in seconds."""
CTRL_DT = 1.0 / CONTROL_HZ
"""Subtask-controller timestep, in seconds."""

SEAT_KINDS = ("chair", "stool", "sofa", "bench", "other")
"""Kinds a seat (and its object) may have."""

SEAT_TOUCH = 0.01
"""The pelvis within this of a seating object counts as touching it, metres (``mj_geomDistance`` when
no contact is listed): a resting pelvis drops out of the contact list for single solver steps, which
would otherwise break the 3.0 s sitting rule. Physics is untouched (geom margins stay 0)."""

PLACE_WIDTH = 0.55
"""Width of one sitting place on a sofa or bench, in metres."""


def apply_transform(points: np.ndarray, transform: np.ndarray) -> np.ndarray:
    """Apply an affine 4x4 transform to points.

    Args:
        points: (n, 3) float, in the transform's source frame.
        transform: (4, 4) float, homogeneous, affine.

    Returns:
        (n, 3) float64 points in the target frame.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    transform = np.asarray(transform, dtype=np.float64)
    return points @ transform[:3, :3].T + transform[:3, 3]


def yaw_quat(yaw: np.ndarray | float) -> np.ndarray:
    """(..., 4) float64 wxyz quaternion of a rotation about +Z by ``yaw`` radians."""
    yaw = np.asarray(yaw, dtype=np.float64)
    zero = np.zeros_like(yaw)
    return np.stack([np.cos(yaw / 2), zero, zero, np.sin(yaw / 2)], axis=-1)


def yaw_rotation(yaw: float) -> np.ndarray:
    """(3, 3) float64 rotation about +Z by ``yaw`` radians."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def n_places(width: float) -> int:
    """Number of sitting places along a seat of ``width`` metres (sofas, benches).

    One place per about ``PLACE_WIDTH`` of width, at least one; chairs and stools are one place.
    """
    return max(1, int(round(float(width) / PLACE_WIDTH)))


# Contact filtering (MuJoCo collides two geoms when contype1 & conaffinity2 or contype2 & conaffinity1).
# Static world (floor, walls, static furniture) never collides with itself; humanoid geoms collide with
# the world and with dynamic furniture but not with themselves; dynamic furniture collides with both.
CONTACT_WORLD = (1, 0)
"""(contype, conaffinity) of static world geoms: floor, walls, static furniture."""
CONTACT_HUMAN = (2, 1)
"""(contype, conaffinity) of humanoid geoms."""
CONTACT_DYNAMIC = (1, 1)
"""(contype, conaffinity) of free-body (dynamic) furniture."""
CONTACT_NONE = (0, 0)
"""(contype, conaffinity) of visual-only geoms."""
MAX_COLLIDING_HUMANS = 29
"""Most humanoids that ``human_contact(k)`` can make touch each other (contact bits 2..30)."""


def human_contact(k: int) -> tuple[int, int]:
    """(contype, conaffinity) of humanoid ``k``'s geoms when humanoids collide with each other.

    Humanoid k owns contact bit k + 2 (its contype) and listens to bit 0 (the world, dynamic
    furniture) and every other humanoid's bit (its conaffinity), so it touches the world and every
    other humanoid but never itself.

    Raises:
        ValueError: ``k`` outside 0..MAX_COLLIDING_HUMANS - 1.
    """
    if not 0 <= k < MAX_COLLIDING_HUMANS:
        raise ValueError(f"`k` should be in 0..{MAX_COLLIDING_HUMANS - 1} (contact bits 2..30): got {k}")
    humans = sum(1 << (j + 2) for j in range(MAX_COLLIDING_HUMANS))
    return 1 << (k + 2), 1 | (humans & ~(1 << (k + 2)))
