"""Who waits for whom, and when to walk around: the traffic rule between people.

Rule (checked at ``TrafficParams.check_hz``): person i *yields* while some person j with a
lower id who is still on their way (not yet on their seat) stands within ``yield_radius`` of
i's pelvis and ahead of i (within ``cone_deg`` of i's direction to its next waypoint). Ids
give a total order, so the lowest-id person among any group never yields and waits cannot
form a cycle. After ``replan_after_s`` of waiting, i re-plans: a path on the grid that keeps
``blocker_radius`` plus i's body radius away from each person who blocks it (and from people
already sitting, whose legs are in front of their seats); when one exists i takes it and stops
waiting, otherwise i keeps waiting and tries again each ``replan_after_s``.

Waiting reaches the controller through ``set_waiting`` when it has one (``SupportsWaiting``);
a re-plan through ``set_waypoints``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrafficParams:
    """Traffic rule settings."""

    yield_radius: float = 1.0  # metres between pelvises within which the higher id waits
    cone_deg: float = 60.0  # degrees either side of the walking direction that count as ahead
    replan_after_s: float = 2.0  # seconds of waiting before a detour is planned
    blocker_radius: float = 0.3  # metres kept around a blocking person's pelvis (plus body radius)
    check_hz: float = 2.0  # how often the rule runs, per second of simulated time
    reach: float = 0.3  # metres from a waypoint at which it counts as passed


def blockers(i: int, positions_xy: np.ndarray, heading_xy: np.ndarray, moving: np.ndarray,
             params: TrafficParams = TrafficParams()) -> list[int]:
    """Ids of the people person ``i`` must yield to now.

    Args:
        i: the person.
        positions_xy: (n, 2) float64 pelvis xy of everyone, world frame, metres.
        heading_xy: (2,) float64 i's walking direction, world frame (need not be unit; zero: i is
            not walking and yields to nobody).
        moving: (n,) bool: who is still on their way (not seated, not given up).
        params: the rule's settings.
    """
    positions_xy = np.asarray(positions_xy, dtype=np.float64).reshape(-1, 2)
    norm = float(np.linalg.norm(heading_xy))
    if norm < 1e-9:
        return []
    direction = np.asarray(heading_xy, dtype=np.float64) / norm
    cos_cone = np.cos(np.radians(params.cone_deg))
    out = []
    for j in range(min(i, len(positions_xy))):
        if not moving[j]:
            continue
        rel = positions_xy[j] - positions_xy[i]
        dist = float(np.linalg.norm(rel))
        if dist < params.yield_radius and (dist < 1e-9 or rel @ direction / dist >= cos_cone):
            out.append(j)
    return out


def next_waypoint(position_xy: np.ndarray, waypoints: np.ndarray, current: int,
                  params: TrafficParams = TrafficParams()) -> int:
    """Index of the waypoint a person heads for: ``current``, advanced past those within ``reach``.

    Args:
        position_xy: (2,) pelvis xy, world frame, metres.
        waypoints: (k, 2) the person's path, world frame, metres.
        current: the index it headed for so far.
    """
    k = int(current)
    while k < len(waypoints) - 1 and np.linalg.norm(waypoints[k] - position_xy) < params.reach:
        k += 1
    return k
