"""The sitting success rule on scripted contacts: 3.0 s unbroken succeeds, 2.9 s or a break fails,
and only pelvis-seat contacts inside the grown footprint at seat height count."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.conventions import CONTROL_HZ
from scenesit.populate.success import SitDetector, SuccessParams, in_footprint, on_seat, sit_success
from scenesit.schema import Seat

SEAT = Seat(0, 5, "chair", [1.0, 2.0, 0.45], [0.0, 1.0, 0.0], [0.5, 0.4], 0.45, True)
PELVIS, SEAT_GEOMS, OTHER = np.array([7]), np.array([20, 21]), 30


def _series(on_from: float, on_to: float, end: float = 6.0, gap_at: float | None = None):
    t = np.arange(int(round(end * CONTROL_HZ)) + 1) / CONTROL_HZ
    on = (t >= on_from - 1e-9) & (t <= on_to + 1e-9)
    if gap_at is not None:
        on[np.argmin(np.abs(t - gap_at))] = False
    return t, on


def test_three_seconds_unbroken_succeed_and_time_to_sit_is_when_contact_began():
    ok, t_sit = sit_success(*_series(1.0, 4.0))
    assert ok and t_sit == pytest.approx(1.0)


def test_two_point_nine_seconds_fail():
    assert sit_success(*_series(1.0, 3.9)) == (False, None)


def test_a_break_restarts_the_clock():
    assert sit_success(*_series(1.0, 4.5, gap_at=2.5)) == (False, None)
    ok, t_sit = sit_success(*_series(1.0, 5.6, gap_at=2.5))  # 2.5+1/60 .. 5.6 is 3.08 s
    assert ok and t_sit == pytest.approx(2.5 + 1 / CONTROL_HZ)


def test_the_detector_never_reverts_and_matches_the_series():
    det = SitDetector()
    t, on = _series(0.5, 3.5)
    flags = [det.update(ti, oi) for ti, oi in zip(t, on)]
    first = flags.index(True)
    assert t[first] == pytest.approx(3.5) and all(flags[first:])
    assert det.time_to_sit == pytest.approx(0.5)


def test_footprint_grows_five_cm_and_height_within_ten_cm():
    # forward is +y: depth 0.4 along y, width 0.5 along x.
    pts = np.array([[1.0, 2.0, 0.45],     # centre
                    [1.0 + 0.29, 2.0, 0.45],   # 0.25 + 0.04 across: inside the grown footprint
                    [1.0 + 0.31, 2.0, 0.45],   # 0.31 > 0.30: out
                    [1.0, 2.0 + 0.24, 0.45],   # 0.20 + 0.04 along: in
                    [1.0, 2.0 - 0.26, 0.45],   # out
                    [1.0, 2.0, 0.54],          # 9 cm above: in
                    [1.0, 2.0, 0.34]])         # 11 cm below: out
    np.testing.assert_array_equal(in_footprint(pts, SEAT), [1, 1, 0, 1, 0, 1, 0])
    np.testing.assert_array_equal(in_footprint(pts[:2], SEAT, SuccessParams(footprint_margin=0.0)), [1, 0])


def test_only_pelvis_contacts_with_the_seat_object_count():
    centre = [[1.0, 2.0, 0.45]]
    assert on_seat([[7, 21]], centre, PELVIS, SEAT_GEOMS, SEAT)
    assert on_seat([[20, 7]], centre, PELVIS, SEAT_GEOMS, SEAT)  # either order
    assert not on_seat([[8, 21]], centre, PELVIS, SEAT_GEOMS, SEAT)  # a thigh on the seat
    assert not on_seat([[7, OTHER]], centre, PELVIS, SEAT_GEOMS, SEAT)  # the pelvis on another object
    assert not on_seat([[7, 21]], [[1.0, 2.6, 0.45]], PELVIS, SEAT_GEOMS, SEAT)  # off the footprint
    assert not on_seat(np.zeros((0, 2)), np.zeros((0, 3)), PELVIS, SEAT_GEOMS, SEAT)
    pairs, points = [[8, 21], [7, 20]], [[1.0, 2.0, 0.45], [1.1, 2.1, 0.47]]
    assert on_seat(pairs, points, PELVIS, SEAT_GEOMS, SEAT)  # the matching pair's point is used
