"""Scoring detected seats against ground truth (tests and ``benchmarks/bench_seats.py``).

Match rule: a detected seat matches a true seat when its object is the true seat's object
(the detected object's majority scan label), its center lies within ``max_center_m`` (3-D)
and its forward within ``max_forward_deg``; each seat matches at most once (greedy, nearest
first).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from scenesit.schema import Seat


@dataclass
class MatchResult:
    """Counts and errors of one or more rooms.

    Attributes:
        n_true: true seats.
        n_detected: detected seats.
        n_matched: matched pairs.
        center_err: (k,) metres, per matched pair.
        forward_err_deg: (k,) degrees, per matched pair.
        per_kind: true kind -> [n_true, n_matched].
        missed: the unmatched true seats.
        spurious: the unmatched detected seats.
    """

    n_true: int = 0
    n_detected: int = 0
    n_matched: int = 0
    center_err: list[float] = field(default_factory=list)
    forward_err_deg: list[float] = field(default_factory=list)
    per_kind: dict[str, list[int]] = field(default_factory=dict)
    missed: list[Seat] = field(default_factory=list)
    spurious: list[Seat] = field(default_factory=list)

    @property
    def recall(self) -> float:
        """Matched / true (1 when there is nothing to find)."""
        return self.n_matched / self.n_true if self.n_true else 1.0

    @property
    def precision(self) -> float:
        """Matched / detected (1 when nothing was detected)."""
        return self.n_matched / self.n_detected if self.n_detected else 1.0

    def add(self, other: "MatchResult") -> None:
        """Accumulate another room's result into this one."""
        self.n_true += other.n_true
        self.n_detected += other.n_detected
        self.n_matched += other.n_matched
        self.center_err += other.center_err
        self.forward_err_deg += other.forward_err_deg
        for kind, (t, m) in other.per_kind.items():
            acc = self.per_kind.setdefault(kind, [0, 0])
            acc[0] += t
            acc[1] += m
        self.missed += other.missed
        self.spurious += other.spurious


def object_labels(point_indices: dict[int, np.ndarray], labels: np.ndarray) -> dict[int, int]:
    """Majority scan label of each detected object.

    Args:
        point_indices: object id -> (k,) int64 indices of its points.
        labels: (n,) int, true piece id per point (-1 structure).

    Returns:
        object id -> piece id (-1 when most of its points are structure).
    """
    out = {}
    for oid, idx in point_indices.items():
        lab = np.asarray(labels)[idx]
        values, counts = np.unique(lab, return_counts=True)
        out[oid] = int(values[np.argmax(counts)]) if len(values) else -1
    return out


def match_seats(detected: list[Seat], truth: list[Seat], object_to_truth: dict[int, int], *,
                max_center_m: float = 0.10, max_forward_deg: float = 20.0) -> MatchResult:
    """Match detected seats to true seats of one room.

    Args:
        detected: detected seats.
        truth: true seats (their ``object_id`` is the piece id).
        object_to_truth: detected object id -> piece id (``object_labels``).
        max_center_m: largest center distance of a match, metres.
        max_forward_deg: largest forward angle of a match, degrees.
    """
    pairs = []
    for i, d in enumerate(detected):
        for j, t in enumerate(truth):
            if object_to_truth.get(d.object_id, -2) != t.object_id:
                continue
            dist = float(np.linalg.norm(d.center - t.center))
            angle = float(np.degrees(np.arccos(np.clip(d.forward @ t.forward, -1.0, 1.0))))
            if dist <= max_center_m and angle <= max_forward_deg:
                pairs.append((dist, angle, i, j))
    used_d, used_t = set(), set()
    result = MatchResult(n_true=len(truth), n_detected=len(detected))
    for dist, angle, i, j in sorted(pairs):
        if i in used_d or j in used_t:
            continue
        used_d.add(i)
        used_t.add(j)
        result.center_err.append(dist)
        result.forward_err_deg.append(angle)
    result.n_matched = len(used_t)
    for j, t in enumerate(truth):
        acc = result.per_kind.setdefault(t.kind, [0, 0])
        acc[0] += 1
        acc[1] += int(j in used_t)
    result.missed = [t for j, t in enumerate(truth) if j not in used_t]
    result.spurious = [d for i, d in enumerate(detected) if i not in used_d]
    return result
