"""Pinhole cameras and camera paths: fixed, orbit, follow-the-humanoid, and auto framing.

A ``Camera`` is a look-at pinhole in the world frame (Z up, metres). A camera path is one
``Camera`` per video frame. ``frame_action`` picks a viewpoint that shows the whole action:
the humanoids' pelvis track over the trajectory plus the seats, from a raised 3/4 view
facing the seats' front, far enough back for the vertical field of view.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from scenesit.errors import InputError

CAMERA_MODES = ("auto", "fixed", "orbit", "follow")
"""Camera modes of ``camera_path`` (``auto``: a fixed camera chosen by ``frame_action``)."""


@dataclass(frozen=True)
class Camera:
    """A look-at pinhole camera.

    Attributes:
        eye: (3,) world frame, metres: the centre of projection.
        target: (3,) world frame, metres: the point seen at the image centre.
        up: (3,) world frame: the direction that is up in the image (need not be unit).
        fovy: vertical field of view, degrees.
    """

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 0.0, 1.0)
    fovy: float = 45.0

    def __post_init__(self) -> None:
        eye, target = np.asarray(self.eye, float), np.asarray(self.target, float)
        if eye.shape != (3,) or target.shape != (3,) or not np.all(np.isfinite([*eye, *target])):
            raise InputError(f"camera eye and target should be 3 finite numbers each: got {self.eye}, {self.target}")
        if np.linalg.norm(eye - target) < 1e-6:
            raise InputError(f"camera eye and target should differ: both are {tuple(eye)}")
        if not 1.0 <= self.fovy <= 170.0:
            raise InputError(f"camera fovy should be 1-170 degrees: got {self.fovy}")

    def view_matrix(self) -> np.ndarray:
        """(4, 4) float64 affine map from world to camera frame (OpenGL: looks down -Z)."""
        eye, target = np.asarray(self.eye, float), np.asarray(self.target, float)
        f = target - eye
        f /= np.linalg.norm(f)
        up = np.asarray(self.up, float)
        if np.linalg.norm(np.cross(f, up)) < 1e-6:  # looking straight along up: pick another
            up = np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        s = np.cross(f, up)
        s /= np.linalg.norm(s)
        u = np.cross(s, f)
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = s, u, -f
        view[:3, 3] = -view[:3, :3] @ eye
        return view

    def projection_matrix(self, aspect: float, near: float, far: float) -> np.ndarray:
        """(4, 4) float64 OpenGL perspective projection (width / height ``aspect``, metres)."""
        t = 1.0 / np.tan(np.radians(self.fovy) / 2)
        proj = np.zeros((4, 4))
        proj[0, 0], proj[1, 1] = t / aspect, t
        proj[2, 2] = (far + near) / (near - far)
        proj[2, 3] = 2 * far * near / (near - far)
        proj[3, 2] = -1.0
        return proj


@dataclass(frozen=True)
class FramingParams:
    """How ``frame_action`` places the camera."""

    fovy: float = 45.0  # degrees
    elevation: float = 36.0  # degrees above the horizon, looking down at the action
    azimuth_offset: float = 35.0  # degrees off the seats' forward axis (a 3/4 view)
    margin: float = 0.5  # metres added around the action box
    person_height: float = 1.8  # metres: the action box reaches this high
    min_distance: float = 2.5  # metres
    follow_distance: float = 4.0  # metres from the pelvis in follow mode
    follow_smoothing: float = 0.25  # seconds: time constant of the follow target's low-pass
    try_azimuths: tuple[float, ...] = (0, 30, -30, 60, -60, 90, -90, 135, -135, 180)  # degrees, in order
    orbit_period: float = 24.0  # seconds per full turn in orbit mode (15 degrees per second)


@dataclass
class ActionExtent:
    """What a camera must show.

    Attributes:
        pelvis: (F, 3) float64, world frame, metres: the first humanoid's pelvis per video
            frame (empty (0, 3) when the model has no humanoid).
        points: (k, 3) float64, world frame: other points of interest (seats, all pelvises).
        seat_forward: (3,) mean forward direction of the seats (zeros when none).
    """

    pelvis: np.ndarray
    points: np.ndarray
    seat_forward: np.ndarray = field(default_factory=lambda: np.zeros(3))


Occlusion = Callable[[np.ndarray, np.ndarray], float]
"""``(eye (3,), points (k, 3)) -> fraction of points hidden`` (see ``occlusion.furniture_occlusion``)."""


def frame_action(extent: ActionExtent, aspect: float, params: FramingParams = FramingParams(), *,
                 occlusion: Occlusion | None = None) -> Camera:
    """A fixed camera that shows the whole action.

    Args:
        extent: pelvis track and points of interest, world frame.
        aspect: image width / height.
        params: framing settings.
        occlusion: when given, the azimuths of ``params.try_azimuths`` (turned from the 3/4
            view of the seats' front) are tried in order and the first that hides the fewest
            points of interest wins.
    """
    pts = np.concatenate([extent.pelvis.reshape(-1, 3), extent.points.reshape(-1, 3)])
    if len(pts) == 0:
        pts = np.zeros((1, 3))
    lo, hi = pts.min(0), pts.max(0)
    lo[2], hi[2] = 0.0, max(hi[2], params.person_height)
    lo[:2] -= params.margin
    hi[:2] += params.margin
    target = (lo + hi) / 2
    target[2] = min(target[2], 0.8)
    fwd = np.asarray(extent.seat_forward, float)
    if np.linalg.norm(fwd[:2]) < 1e-6:
        # No seats: look along the direction of travel's normal, or from -Y by default.
        travel = extent.pelvis[-1] - extent.pelvis[0] if len(extent.pelvis) > 1 else np.zeros(3)
        fwd = np.array([-travel[1], travel[0], 0.0]) if np.linalg.norm(travel[:2]) > 0.3 else np.array([0, -1.0, 0])
    azimuth = np.arctan2(fwd[1], fwd[0]) + np.radians(params.azimuth_offset)
    if occlusion is None:
        return _framed(azimuth, lo, hi, target, aspect, params)
    look_at = np.concatenate([pts, pts + [0.0, 0.0, 0.5]])  # the pelvis and the chest above it
    best, best_hidden = None, 2.0
    for turn in params.try_azimuths:
        cam = _framed(azimuth + np.radians(turn), lo, hi, target, aspect, params)
        hidden = occlusion(np.asarray(cam.eye), look_at)
        if hidden < best_hidden - 1e-9:
            best, best_hidden = cam, hidden
    return best


def _framed(azimuth: float, lo: np.ndarray, hi: np.ndarray, target: np.ndarray, aspect: float,
            params: FramingParams) -> Camera:
    """The camera at ``azimuth`` (radians) that fits the box lo..hi around ``target``."""
    back = _direction(azimuth, params.elevation)  # from the target towards the eye
    side = np.cross(-back, [0.0, 0.0, 1.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, -back)
    # Each corner c = target + o must satisfy |o.side| <= tan(hx) (d - o.back), same for up.
    tan_y = np.tan(np.radians(params.fovy) / 2)
    tan_x = tan_y * aspect
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]) - target
    need = corners @ back + np.maximum(np.abs(corners @ side) / tan_x, np.abs(corners @ up) / tan_y)
    distance = max(params.min_distance, float(need.max()))
    return Camera(eye=tuple(target + distance * back), target=tuple(target), fovy=params.fovy)


def camera_path(mode: str, n_frames: int, extent: ActionExtent, aspect: float, fps: float, *,
                eye=None, target=None, params: FramingParams = FramingParams(),
                occlusion: Occlusion | None = None) -> list[Camera]:
    """One camera per video frame.

    Args:
        mode: one of ``CAMERA_MODES``.
        n_frames: number of video frames.
        extent: the action to frame, with the pelvis track sampled at the video frames.
        aspect: image width / height.
        fps: video frames per second (follow smoothing is in seconds).
        eye, target: (3,) world frame, metres: override the framed camera's eye / target
            (fixed and auto: the camera itself; orbit: circle ``target`` at ``eye``'s radius
            and height; follow: keep ``eye - target`` as the offset from the smoothed pelvis).
        params: framing settings.
        occlusion: lets auto framing avoid viewpoints where furniture hides the action.

    Raises:
        InputError: unknown mode, or follow mode without a humanoid pelvis.
    """
    if mode not in CAMERA_MODES:
        raise InputError(f"camera should be one of {', '.join(CAMERA_MODES)}: got {mode!r}")
    base = frame_action(extent, aspect, params, occlusion=occlusion)
    if eye is not None or target is not None:
        base = replace(base, eye=tuple(eye) if eye is not None else base.eye,
                       target=tuple(target) if target is not None else base.target)
    if mode in ("auto", "fixed"):
        return [base] * n_frames
    if mode == "orbit":
        return _orbit(base, n_frames, 2 * np.pi / (params.orbit_period * fps))
    return _follow(base, extent, fps, params, eye_given=eye is not None)


def _direction(azimuth: float, elevation_deg: float) -> np.ndarray:
    el = np.radians(elevation_deg)
    return np.array([np.cos(azimuth) * np.cos(el), np.sin(azimuth) * np.cos(el), np.sin(el)])


def _orbit(base: Camera, n_frames: int, step: float) -> list[Camera]:
    """Circle the target at constant height, ``step`` radians per frame."""
    center, eye = np.asarray(base.target), np.asarray(base.eye)
    offset = eye - center
    radius, height = np.linalg.norm(offset[:2]), offset[2]
    start = np.arctan2(offset[1], offset[0])
    angles = start + step * np.arange(n_frames)
    return [replace(base, eye=(center[0] + radius * np.cos(a), center[1] + radius * np.sin(a), center[2] + height))
            for a in angles]


def _follow(base: Camera, extent: ActionExtent, fps: float, params: FramingParams, *,
            eye_given: bool) -> list[Camera]:
    if len(extent.pelvis) == 0:
        raise InputError("camera 'follow' needs a humanoid (a body named '*pelvis') in the model")
    # Low-pass the pelvis so the camera does not shake with each step.
    alpha = 1.0 - np.exp(-1.0 / (max(fps, 1e-6) * params.follow_smoothing))
    track = np.empty_like(extent.pelvis)
    track[0] = extent.pelvis[0]
    for k in range(1, len(track)):
        track[k] = track[k - 1] + alpha * (extent.pelvis[k] - track[k - 1])
    track[:, 2] = np.clip(track[:, 2], 0.5, 1.2)
    offset = np.asarray(base.eye) - np.asarray(base.target)
    if not eye_given:  # the framed camera stands back for the whole action: come closer
        offset *= params.follow_distance / np.linalg.norm(offset)
    return [replace(base, eye=tuple(t + offset), target=tuple(t)) for t in track]
