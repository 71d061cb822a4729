"""The sitting success rule (DESIGN.md, evaluation protocol), as pure functions of contacts over time.

A person is *on the seat* at an instant when some contact between their pelvis geom and a geom
of the seat's object has its contact point inside the seat's footprint grown by
``footprint_margin`` (in the seat's own frame: ``forward`` and the horizontal axis across it) and
within ``height_tol`` of the seat height. They *sit* (success) once that has held continuously for
``hold_s`` seconds; the time to sit is when that unbroken stretch began.

``on_seat`` judges one instant from contacts; ``sit_success`` judges a whole sampled series;
``SitDetector`` is the same rule, fed one sample at a time (the simulation loop uses it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenesit.schema import Seat


@dataclass(frozen=True)
class SuccessParams:
    """The success rule's thresholds."""

    hold_s: float = 3.0  # seconds of unbroken seat contact
    footprint_margin: float = 0.05  # metres the seat footprint grows on every side
    height_tol: float = 0.10  # metres: |contact z - seat height| at most this

    @property
    def eps(self) -> float:
        """Seconds of slack in the hold test (sampled clocks do not land on 3.0 exactly)."""
        return 1e-6


def in_footprint(points_world: np.ndarray, seat: Seat, params: SuccessParams = SuccessParams()) -> np.ndarray:
    """(n,) bool: which (n, 3) world points (metres) lie in the grown seat footprint at seat height.

    The footprint is the seat's ``size`` (width across, depth along ``forward``) centred on
    ``seat.center``; the height test is against ``seat.height``.
    """
    p = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
    rel = p[:, :2] - seat.center[:2]
    fwd = seat.forward[:2]
    across = np.array([-fwd[1], fwd[0]])
    along_d, across_d = rel @ fwd, rel @ across
    width, depth = seat.size
    m = params.footprint_margin
    return ((np.abs(along_d) <= depth / 2 + m) & (np.abs(across_d) <= width / 2 + m)
            & (np.abs(p[:, 2] - seat.height) <= params.height_tol))


def on_seat(contact_geoms: np.ndarray, contact_points: np.ndarray, pelvis_geoms: np.ndarray,
            seat_geoms: np.ndarray, seat: Seat, params: SuccessParams = SuccessParams()) -> bool:
    """Whether one instant's contacts put the pelvis on the seat.

    Args:
        contact_geoms: (ncon, 2) int geom id pairs (``data.contact.geom``).
        contact_points: (ncon, 3) float64 contact positions, world frame, metres (``data.contact.pos``).
        pelvis_geoms: (k,) int the person's pelvis geom ids.
        seat_geoms: (m,) int geom ids of the seat's object.
        seat: the target seat.
        params: thresholds.
    """
    geoms = np.asarray(contact_geoms, dtype=np.int64).reshape(-1, 2)
    if geoms.size == 0:
        return False
    a_pelvis, b_pelvis = np.isin(geoms[:, 0], pelvis_geoms), np.isin(geoms[:, 1], pelvis_geoms)
    a_seat, b_seat = np.isin(geoms[:, 0], seat_geoms), np.isin(geoms[:, 1], seat_geoms)
    pair = (a_pelvis & b_seat) | (b_pelvis & a_seat)
    if not pair.any():
        return False
    return bool(in_footprint(np.asarray(contact_points).reshape(-1, 3)[pair], seat, params).any())


class SitDetector:
    """The hold rule, one sample at a time: call ``update(t, touching)`` in time order."""

    def __init__(self, params: SuccessParams = SuccessParams()) -> None:
        self.params = params
        self._run_start: float | None = None
        self.success = False
        self.time_to_sit: float | None = None

    def update(self, t: float, touching: bool) -> bool:
        """Feed one sample (``t`` seconds, increasing); returns ``success`` so far (it never reverts)."""
        if self.success:
            return True
        if not touching:
            self._run_start = None
            return False
        if self._run_start is None:
            self._run_start = float(t)
        if t - self._run_start >= self.params.hold_s - self.params.eps:
            self.success, self.time_to_sit = True, self._run_start
        return self.success

    @property
    def touching_since(self) -> float | None:
        """Start (seconds) of the current unbroken stretch on the seat, or None."""
        return self._run_start


def sit_success(times: np.ndarray, touching: np.ndarray,
                params: SuccessParams = SuccessParams()) -> tuple[bool, float | None]:
    """Judge a sampled series: (success, time to sit in seconds or None).

    Args:
        times: (T,) float64 seconds, increasing (e.g. every 60 Hz control step).
        touching: (T,) bool ``on_seat`` at each sample. A stretch is unbroken when every sample
            in it is True; it lasts from its first sample's time to its last's.
        params: thresholds.
    """
    detector = SitDetector(params)
    for t, on in zip(np.asarray(times, dtype=np.float64), np.asarray(touching, dtype=bool)):
        if detector.update(float(t), bool(on)):
            break
    return detector.success, detector.time_to_sit
