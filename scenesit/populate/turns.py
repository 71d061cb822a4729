"""Who sets off when: people bound for neighbouring seats take turns.

People whose seats' front points lie within ``TurnParams.group_radius`` of each other (chained: the
places of one sofa, chairs round a table) form a *group*. In a group one person is under way at a
time; the others stand where they spawned (the standing pose's PD targets) until everyone before
them is *over*: seated, fallen, or out of their time (``simulate.SimParams.duration_s`` from setting
off). Without turns the people of a sofa met at its front, where one walks across the others' seats
to its own and the rest turn and sit: in 6 generated rooms 12 of 22 falls came with another person
touching (``benchmarks/bench_populate.py``'s failure counts show what is left).

Order within a group: first whoever's last leg (the walk across the seat's front, ``seating.approach_route``)
passes more of the others' front points, so nobody walks past the legs of someone already seated;
then the shorter path. ``groups`` and ``order`` are the rule as pure functions; ``Turns`` keeps the
state through a run (the simulation loop asks it who may set off).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components


@dataclass(frozen=True)
class TurnParams:
    """Turn-taking settings (metres)."""

    group_radius: float = 1.5
    """Front points this close put two seats in one group: two people turning and sitting side by side
    swing their arms and legs about 0.5 m beyond their pelvis."""
    passes: float = 0.5
    """A front point within this of a last leg counts as passed on the way."""


def groups(fronts: np.ndarray, radius: float = TurnParams.group_radius) -> np.ndarray:
    """(n,) int group label per person (0, 1, ...; first-seen order), chaining front points closer than ``radius``.

    Args:
        fronts: (n, 2) float64 world xy of each person's seat front point, metres.
    """
    fronts = np.asarray(fronts, dtype=np.float64).reshape(-1, 2)
    near = np.linalg.norm(fronts[:, None] - fronts[None], axis=2) < radius
    return connected_components(csr_matrix(near), directed=False)[1].astype(np.int64)


def _segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(m,) metres from each of ``points`` (m, 2) to the segment a-b."""
    d = b - a
    t = np.clip((points - a) @ d / max(float(d @ d), 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * d), axis=1)


def order(fronts: np.ndarray, waypoints: Sequence[np.ndarray], lengths: Sequence[float],
          params: TurnParams = TurnParams()) -> list[list[int]]:
    """Each group's people in the order they set off (groups in first-seen order).

    Args:
        fronts: (n, 2) world xy of each person's seat front point, metres.
        waypoints: per person (k, 2) world xy of the planned path, its last point the front point.
        lengths: per person the planned path's length, metres.
    """
    fronts = np.asarray(fronts, dtype=np.float64).reshape(-1, 2)
    label = groups(fronts, params.group_radius)
    passed = np.zeros(len(fronts), dtype=np.int64)
    for i, way in enumerate(waypoints):
        way = np.asarray(way, dtype=np.float64).reshape(-1, 2)
        if len(way) < 2:
            continue
        mates = np.flatnonzero((label == label[i]) & (np.arange(len(fronts)) != i))
        passed[i] = int(np.sum(_segment_distance(fronts[mates], way[-2], way[-1]) < params.passes))
    return [sorted(np.flatnonzero(label == g).tolist(), key=lambda i: (-passed[i], lengths[i], i))
            for g in range(int(label.max()) + 1 if len(label) else 0)]


class Turns:
    """Who may set off, through a run.

    Args:
        fronts, waypoints, lengths: as in ``order``, for the people in id order.
        budget_s: seconds a person has from setting off before they count as over.
        params: settings.
    """

    def __init__(self, fronts: np.ndarray, waypoints: Sequence[np.ndarray], lengths: Sequence[float],
                 budget_s: float, params: TurnParams = TurnParams()) -> None:
        self.queues = order(fronts, waypoints, lengths, params)
        self.budget_s = float(budget_s)
        self.departed_at: list[float | None] = [None] * len(fronts)

    def over(self, i: int, t: float, seated: bool, fallen: bool) -> bool:
        """Whether person ``i`` is done at time ``t``: seated, fallen, or set off ``budget_s`` ago."""
        start = self.departed_at[i]
        return seated or fallen or (start is not None and t - start >= self.budget_s - 1e-9)

    def set_off(self, t: float, seated: Sequence[bool], fallen: Sequence[bool]) -> list[int]:
        """The people who set off now (time ``t``, seconds): in each group the next one once all before are over.

        Args:
            seated, fallen: per person, in id order.
        """
        out = []
        for queue in self.queues:
            for i in queue:
                if self.departed_at[i] is None:
                    self.departed_at[i] = t
                    out.append(i)
                if not self.over(i, t, seated[i], fallen[i]):
                    break
        return out

    def all_over(self, t: float, seated: Sequence[bool], fallen: Sequence[bool]) -> bool:
        """Whether everybody has set off and is over."""
        return all(d is not None and self.over(i, t, seated[i], fallen[i]) for i, d in enumerate(self.departed_at))
