"""The traffic rule: the higher id yields to a lower id within 1 m ahead, never the other way, and anyone
yields to a person standing still waiting for their turn."""
from __future__ import annotations

import numpy as np

from scenesit.populate.traffic import TrafficParams, blockers, next_waypoint

MOVING = np.array([True, True, True])


def test_the_higher_id_yields_to_a_lower_id_ahead_within_a_metre():
    xy = np.array([[0.8, 0.0], [0.0, 0.0], [5.0, 5.0]])
    assert blockers(1, xy, np.array([1.0, 0.0]), MOVING) == [0]
    assert blockers(0, xy, np.array([-1.0, 0.0]), MOVING) == []  # 0 never yields to 1
    assert blockers(1, xy, np.array([-1.0, 0.0]), MOVING) == []  # person 0 is behind
    assert blockers(1, xy, np.array([0.0, 1.0]), MOVING) == []  # 90 degrees off: not ahead
    assert blockers(1, xy, np.array([1.0, 1.2]), MOVING) == [0]  # 50 degrees: inside the 60 degree cone
    assert blockers(1, xy, np.zeros(2), MOVING) == []  # not walking


def test_far_or_seated_people_do_not_block():
    xy = np.array([[1.1, 0.0], [0.0, 0.0], [0.5, 0.0]])
    assert blockers(1, xy, np.array([1.0, 0.0]), MOVING) == []  # 1.1 m
    assert blockers(2, xy, np.array([-1.0, 0.0]), MOVING) == [1]
    assert blockers(2, xy, np.array([-1.0, 0.0]), np.array([True, False, True])) == []  # 1 sits
    assert blockers(1, xy, np.array([1.0, 0.0]), MOVING, TrafficParams(yield_radius=1.2)) == [0]


def test_a_person_waiting_for_their_turn_blocks_whatever_their_id():
    xy = np.array([[0.0, 0.0], [0.8, 0.0], [5.0, 5.0]])
    assert blockers(0, xy, np.array([1.0, 0.0]), MOVING) == []  # 1 under way: 0 has right of way
    standing = np.array([False, True, False])
    assert blockers(0, xy, np.array([1.0, 0.0]), MOVING, standing=standing) == [1]  # 1 cannot step aside
    assert blockers(0, xy, np.array([-1.0, 0.0]), MOVING, standing=standing) == []  # behind: no matter


def test_waypoints_advance_once_reached():
    path = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    assert next_waypoint(np.array([0.0, 0.0]), path, 0) == 0
    assert next_waypoint(np.array([0.9, 0.0]), path, 0) == 1
    assert next_waypoint(np.array([1.9, 0.0]), path, 1) == 2
    assert next_waypoint(np.array([5.0, 0.0]), path, 2) == 2  # the last one is kept
