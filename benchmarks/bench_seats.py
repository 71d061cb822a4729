"""Seat detection benchmark: recall, precision, errors and speed on unseen synth rooms.

``python -m benchmarks.bench_seats [N_ROOMS]`` scans two sets of rooms, 200,000 points each:
seeds 1000.. (the benchmark set of earlier rounds) and seeds 2000.. (a fresh set, first run
when it was added), neither used by the tests nor while tuning the detector (those use
dev seeds 500-799). It matches detected seats to the truth (same object, center within
10 cm, forward within 20 deg) and times ``detect`` alone. Bundled rooms
(``scenes/*/truth.json`` next to their ``scan.ply``) are scored too (by center and forward
only: no per-point labels there).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

_SEED_SETS = ((1000, "benchmark set"), (2000, "fresh set"))  # (first seed, name)
_N_POINTS = 200_000
_COMMAND = "python -m benchmarks.bench_seats"


def _world(points: np.ndarray):
    from scenesit.reconstruct import WorldScan

    return WorldScan(points=points, colors=None, normals=None, faces=None, input_to_world=np.eye(4),
                     up_input=np.array([0.0, 0.0, 1.0]), scale=1.0, floor_inlier_fraction=0.0)


def _synth(seed0: int, n_rooms: int):
    """(MatchResult, detection times) over synth rooms ``seed0 .. seed0 + n_rooms - 1``."""
    from rich.progress import track

    from scenesit.affordance import MatchResult, detect, match_seats, object_labels
    from scenesit.synth import generate_room, scan_room

    total, times = MatchResult(), []
    for seed in track(range(seed0, seed0 + n_rooms), description=f"seat benchmark {seed0}..", transient=True):
        room = generate_room(seed)
        scan = scan_room(room, np.random.default_rng([seed, 1]), n_points=_N_POINTS)
        t0 = time.perf_counter()
        detection = detect(_world(scan.points))
        times.append(time.perf_counter() - t0)
        labels = object_labels({s.id: s.point_indices for s in detection.segments}, scan.labels)
        total.add(match_seats(detection.seats, room.seats, labels))
    return total, np.array(times)


def _bundled() -> list[str]:
    """One markdown row per bundled room: seats found / true."""
    from scenesit.affordance import detect_seats
    from scenesit.schema import SeatsDocument

    rows = []
    for truth_path in sorted(Path("scenes").glob("*/truth.json")):
        scan = truth_path.parent / "scan.ply"
        if not scan.exists():
            continue
        truth = SeatsDocument.load(truth_path).seats
        seats = detect_seats(scan)
        found = sum(any(np.linalg.norm(s.center - t.center) <= 0.10 and s.forward @ t.forward >= np.cos(np.radians(20))
                        for s in seats) for t in truth)
        rows.append(f"| {truth_path.parent.name} | {len(truth)} | {found} | {len(seats)} |")
    return rows


def _set_lines(name: str, seed0: int, n_rooms: int) -> list[str]:
    """The markdown lines of one seed set."""
    import platform

    total, times = _synth(seed0, n_rooms)
    ce, fe = np.array(total.center_err), np.array(total.forward_err_deg)
    lines = [f"### {name}: seeds {seed0}-{seed0 + n_rooms - 1}", "",
             "| measure | value |", "|---|---|",
             f"| true seats | {total.n_true} |", f"| detected seats | {total.n_detected} |",
             f"| recall | {100 * total.recall:.1f} % |", f"| precision | {100 * total.precision:.1f} % |",
             f"| center error, median / 95th pct | {100 * np.median(ce):.1f} / {100 * np.percentile(ce, 95):.1f} cm |",
             f"| forward error, median / 95th pct | {np.median(fe):.1f} / {np.percentile(fe, 95):.1f} deg |",
             f"| detect() time per {_N_POINTS:,}-point room, median / max | {np.median(times):.2f} / "
             f"{times.max():.2f} s ({platform.processor() or platform.machine()}, 1 thread) |", "",
             "| kind | true | matched | recall |", "|---|---|---|---|"]
    for kind, (n, m) in sorted(total.per_kind.items()):
        lines.append(f"| {kind} | {n} | {m} | {100 * m / max(n, 1):.1f} % |")
    return lines + [""]


def main(n_rooms: int = 50) -> str:
    """Run the benchmark; returns its markdown section."""
    lines = [f"## Seat detection (`{_COMMAND}`)", "",
             f"{n_rooms} synth rooms per set, {_N_POINTS:,} scan points each (`scenesit.synth.scan_room`: "
             "panoramic viewpoints, one in front of each seating object, the rest spread over the free floor); "
             "a match: same object, center within 10 cm, forward within 20 deg.", ""]
    for seed0, name in _SEED_SETS:
        lines += _set_lines(name, seed0, n_rooms)
    bundled = _bundled()
    if bundled:
        lines += ["Bundled rooms (scenes/*/scan.ply vs truth.json):", "",
                  "| room | true seats | found | detected |", "|---|---|---|---|"] + bundled
    return "\n".join(lines).rstrip("\n")


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("seats", main(*(int(a) for a in sys.argv[1:])))
