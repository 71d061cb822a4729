"""Kinematic plausibility of a clip: foot sliding, floor penetration, centre of mass over the feet.

A foot is in contact on a frame when its lowest sole corner is within ``contact_height`` of
the floor. Its slide between two frames is the mean horizontal travel of the sole corners in
contact on both; a *step* (contact phase) sums those over consecutive contact frames.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from scenesit.motion.clip import MotionClip
from scenesit.motion.kinematics import HumanoidKinematics


@dataclass(frozen=True)
class CheckLimits:
    """Pass marks of ``ClipChecks.passed``."""

    slide_per_step: float = 0.02   # m, largest foot travel during one contact phase
    penetration: float = 0.01      # m, deepest point below the floor
    com_margin: float = 0.0        # m, CoM at least this far inside the support polygon


@dataclass(frozen=True)
class ClipChecks:
    """Numbers of one clip (metres, seconds).

    Attributes:
        clip: clip name.
        steps: contact phases counted (both feet).
        max_slide_per_step: largest horizontal travel of a foot during one contact phase.
        max_slide_per_frame: largest travel between two frames.
        max_penetration: deepest point of any geom below the floor (0 if none).
        min_com_margin: smallest signed distance of the CoM's floor projection inside the
            support polygon of the feet in contact (negative: outside), over the frames before
            the pelvis meets the seat (all frames without a seat); None when not checked.
        seat_contact_time: when the pelvis capsule first comes within 5 mm of the seat height.
        final_pelvis_gap: pelvis-capsule bottom minus seat height on the last frame.
    """

    clip: str
    steps: int
    max_slide_per_step: float
    max_slide_per_frame: float
    max_penetration: float
    min_com_margin: float | None = None
    seat_contact_time: float | None = None
    final_pelvis_gap: float | None = None

    def passed(self, limits: CheckLimits = CheckLimits()) -> bool:
        """Whether every number is within ``limits``."""
        ok = self.max_slide_per_step < limits.slide_per_step and self.max_penetration < limits.penetration
        return ok and (self.min_com_margin is None or self.min_com_margin > limits.com_margin)

    def to_json(self) -> dict:
        """The numbers as a JSON-ready dict (rounded to 0.1 mm)."""
        return {k: (round(float(v), 4) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def _polygon_margin(points_xy: np.ndarray, p: np.ndarray) -> float:
    """Signed distance (m) of ``p`` inside the convex hull of ``points_xy`` (negative outside)."""
    try:
        hull = ConvexHull(points_xy)
    except QhullError:
        return -np.inf
    return float(-np.max(hull.equations[:, :2] @ p + hull.equations[:, 2]))


def check_clip(clip: MotionClip, *, seat_height: float | None = None, check_com: bool = False,
               contact_height: float = 0.01, kin: HumanoidKinematics | None = None) -> ClipChecks:
    """Measure a clip's sliding, penetration and (optionally) balance.

    Args:
        clip: the clip (our humanoid's joints).
        seat_height: seat surface height, metres, for a sit clip (ends the balance check).
        check_com: check the centre of mass over the support polygon.
        contact_height: a sole corner this close to the floor (metres) is in contact.
        kin: a kinematics model to reuse.

    Returns:
        The numbers.
    """
    kin = kin or HumanoidKinematics()
    corners, com, lowest, pelvis = [], [], [], []
    for q in clip.qpos:
        kin.forward(q)
        corners.append(kin.sole_corners())
        com.append(kin.com())
        lowest.append(kin.lowest_points().min())
        pelvis.append(kin.pelvis_bottom())
    corners, com, pelvis = np.array(corners), np.array(com), np.array(pelvis)   # (T, 2, 4, 3), (T, 3), (T,)
    touching = corners[..., 2] < contact_height                                # (T, 2, 4)
    in_contact = touching.any(axis=2)                                          # (T, 2)
    # Contact phases: rising edges of each foot's contact flag (a foot down on frame 0 starts one).
    starts = in_contact & ~np.vstack([np.zeros((1, 2), bool), in_contact[:-1]])
    steps, slide_step, slide_frame = int(starts.sum()), 0.0, 0.0
    for foot in range(2):
        run = 0.0
        for t in range(1, clip.n_frames):
            both = touching[t - 1, foot] & touching[t, foot]
            if starts[t, foot] or not both.any():
                run = 0.0
            if both.any():
                d = float(np.linalg.norm(corners[t, foot, both, :2] - corners[t - 1, foot, both, :2], axis=1).mean())
                run += d
                slide_frame, slide_step = max(slide_frame, d), max(slide_step, run)
    contact_time = margin = gap = None
    if seat_height is not None:
        on_seat = np.flatnonzero(pelvis <= seat_height + 0.005)
        end = int(on_seat[0]) if on_seat.size else clip.n_frames
        contact_time = float(end / clip.fps) if on_seat.size else None
        gap = float(pelvis[-1] - seat_height)
    else:
        end = clip.n_frames
    if check_com:
        margins = [_polygon_margin(corners[t][touching[t]][:, :2], com[t, :2]) for t in range(end)]
        margin = float(min(margins))
    return ClipChecks(clip.name, steps, slide_step, slide_frame, max(0.0, -float(min(lowest))),
                      margin, contact_time, gap)
