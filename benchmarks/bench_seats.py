"""Seat detection benchmark: recall, precision, errors and speed on unseen synth rooms.

``python -m benchmarks.bench_seats [N_ROOMS] [--realism all|easy|hard]`` scans sets of rooms,
200,000 points each: easy seeds 1000.. (the benchmark set of earlier rounds) and 2000.. (a
fresh set, first run when it was added), and hard seeds 3000.. (``generate_room(seed,
"hard")``, scanned along one walking path; first run when it was added), none used by the
tests nor while tuning the detector (those use dev seeds 500-799). It matches detected seats
to the truth (same object, center within 10 cm, forward within 20 deg) and times ``detect``
alone. Hard rooms are also scored per seat category (truth ``tags``: bar stools,
sectional places, chairs tucked under tables): recall and errors of the category's seats
matched against all detections. Seats detected on a bed are counted apart (a bed is not a
seat in the truth, nor a wrong answer). Bundled rooms (``scenes/*/truth.json`` next to their
``scan.ply``) are scored too (by center and forward only: no per-point labels there).
``--realism all`` (the default) writes ``benchmarks/results/seats.md``; ``easy`` or ``hard``
alone print their section and write nothing. ``--points N`` scans N points per room instead
(e.g. ``1 --realism hard --points 1000000``: detection time on a million points).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

_SEED_SETS = ((1000, "benchmark set"), (2000, "fresh set"))  # (first seed, name) of easy rooms
_HARD_SEED0 = 3000  # first seed of the hard rooms
_CATEGORIES = (("bar stools", "bar_stool"), ("sectional places", "sectional"),
               ("seats under tables", "under_table"), ("seats with a cushion", "cushion"),
               ("seats in a corner", "in_corner"))  # (row name, truth tag)
_SEEN = "seen"  # the row of the seats the scan saw (``_seen``)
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


def _hard(seed0: int, n_rooms: int):
    """(overall MatchResult, {tag: MatchResult}, detections on beds, detection times) over hard rooms."""
    from rich.progress import track

    from scenesit.affordance import MatchResult, detect, match_seats, object_labels
    from scenesit.synth import generate_room, scan_room

    total, per_tag, on_beds, times = MatchResult(), {t: MatchResult() for t in [*(t for _, t in _CATEGORIES), _SEEN]}, 0, []
    for seed in track(range(seed0, seed0 + n_rooms), description=f"hard seat benchmark {seed0}..", transient=True):
        room = generate_room(seed, "hard")
        scan = scan_room(room, np.random.default_rng([seed, 1]), n_points=_N_POINTS)
        t0 = time.perf_counter()
        detection = detect(_world(scan.points))
        times.append(time.perf_counter() - t0)
        labels = object_labels({s.id: s.point_indices for s in detection.segments}, scan.labels)
        beds = {p.id for p in room.pieces if p.kind == "bed"}
        seats = [d for d in detection.seats if labels.get(d.object_id, -1) not in beds]
        on_beds += len(detection.seats) - len(seats)
        total.add(match_seats(seats, room.seats, labels))
        for _, tag in _CATEGORIES:
            subset = [t for t in room.seats if tag in t.tags]
            if subset:
                per_tag[tag].add(match_seats(seats, subset, labels))
        seen = [t for t in room.seats if _seen(t, scan)]
        if seen:
            per_tag[_SEEN].add(match_seats(seats, seen, labels))
    return total, per_tag, on_beds, np.array(times)


def _seen(seat, scan, reach: float = 0.35, min_points: int = 30) -> bool:
    """Whether the scan saw a true seat: at least ``min_points`` of its object's points within ``reach`` metres
    (xy) of its centre, from 0.1 m under the seat to 0.6 m over it (its top, or its back). A seat never seen
    (a bar stool the walk never faced) cannot be found; the benchmark counts it in all rows but this one."""
    pts = scan.points[scan.labels == seat.object_id]
    near = (np.linalg.norm(pts[:, :2] - seat.center[:2], axis=1) < reach) & \
           (pts[:, 2] > seat.center[2] - 0.1) & (pts[:, 2] < seat.center[2] + 0.6)
    return int(np.count_nonzero(near)) >= min_points


def _hard_lines(seed0: int, n_rooms: int) -> list[str]:
    """The markdown lines of the hard set, overall and per category."""
    import platform

    total, per_tag, on_beds, times = _hard(seed0, n_rooms)
    lines = [f"### hard rooms: seeds {seed0}-{seed0 + n_rooms - 1} (`generate_room(seed, \"hard\")`)", "",
             "Multi-room and L-shaped plans, furniture against walls and each other, clutter, one walking "
             "scan path (`scenesit.synth.hard`, `scenesit.synth.walk`).", "",
             "| seats | true | detected | recall | precision | center error median / 95th | forward error median / 95th |",
             "|---|---|---|---|---|---|---|", "| all | " + _row(total, precision=True)]
    for name, tag in _CATEGORIES:
        lines.append(f"| {name} (`{tag}`) | " + _row(per_tag[tag], precision=False))
    lines.append("| seats the scan saw (30+ points of the seat's object at it, `_seen`) | "
                 + _row(per_tag[_SEEN], precision=False))
    lines += ["", f"Seats detected on beds (not counted): {on_beds}. detect() per {_N_POINTS:,}-point room, "
              f"median / max: {np.median(times):.2f} / {times.max():.2f} s "
              f"({platform.processor() or platform.machine()}, 1 thread).", "",
              "| kind | true | matched | recall |", "|---|---|---|---|"]
    for kind, (n, m) in sorted(total.per_kind.items()):
        lines.append(f"| {kind} | {n} | {m} | {100 * m / max(n, 1):.1f} % |")
    return lines + [""]


def _row(r, *, precision: bool) -> str:
    """Table cells (after the first) of one MatchResult."""
    ce, fe = np.array(r.center_err), np.array(r.forward_err_deg)
    err = (lambda a, scale, unit: f"{scale * np.median(a):.1f} / {scale * np.percentile(a, 95):.1f} {unit}"
           if len(a) else "-")
    det = str(r.n_detected) if precision else "-"
    prec = f"{100 * r.precision:.1f} %" if precision else "-"
    return (f"{r.n_true} | {det} | {100 * r.recall:.1f} % | {prec} | {err(ce, 100, 'cm')} | "
            f"{err(fe, 1, 'deg')} |")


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


def main(n_rooms: int = 50, realism: str = "all") -> str:
    """Run the benchmark; returns its markdown section.

    Args:
        n_rooms: rooms per seed set.
        realism: "all" (easy sets, the hard set, bundled rooms), "easy" or "hard".
    """
    if realism not in ("all", "easy", "hard"):
        raise ValueError(f"`realism` should be all, easy or hard: got {realism!r}")
    lines = [f"## Seat detection (`{_COMMAND}`)", "",
             f"{n_rooms} synth rooms per set, {_N_POINTS:,} scan points each (easy rooms: `scenesit.synth.scan_room` "
             "panoramic viewpoints, one in front of each seating object, the rest spread over the free floor; "
             "hard rooms: one walking path); a match: same object, center within 10 cm, forward within 20 deg.", ""]
    if realism in ("all", "hard"):
        lines += _hard_lines(_HARD_SEED0, n_rooms)
    if realism in ("all", "easy"):
        for seed0, name in _SEED_SETS:
            lines += _set_lines(name, seed0, n_rooms)
    bundled = _bundled() if realism == "all" else []
    if bundled:
        lines += ["Bundled rooms (scenes/*/scan.ply vs truth.json):", "",
                  "| room | true seats | found | detected |", "|---|---|---|---|"] + bundled
    return "\n".join(lines).rstrip("\n")


if __name__ == "__main__":
    import argparse

    from benchmarks.run import write_section

    parser = argparse.ArgumentParser(description="seat detection benchmark")
    parser.add_argument("n_rooms", nargs="?", type=int, default=50, help="rooms per seed set")
    parser.add_argument("--realism", choices=("all", "easy", "hard"), default="all",
                        help="all (default: writes results/seats.md), or one set printed only")
    parser.add_argument("--points", type=int, default=_N_POINTS,
                        help=f"scan points per room (default {_N_POINTS:,}; other counts print only)")
    args = parser.parse_args()
    if args.points != _N_POINTS and args.realism == "all":
        parser.error("--points other than the default needs --realism easy or hard (results/seats.md is for the default)")
    _N_POINTS = args.points
    section = main(args.n_rooms, args.realism)
    if args.realism == "all":
        write_section("seats", section)
    else:
        print(section)
