"""Where a dropped pelvis-like capsule comes to rest on each detected seat of the default room.

The scene is what ``scenesit build-scene scenes/default/scan.ply`` makes (300k points). For
each detected seat ``scenesit.sim.seat_probe.drop_on_seats`` drops a capsule (radius 8 cm,
lying across the seat, 25 kg, rolling friction) from 30 cm above the seat center; after 2 s of
physics its bottom's height is compared with the seat height. ``tests/test_pipeline.py`` asserts the same within 3 cm on a 100k-point
subsample; this reports the numbers.

    .venv/bin/python -m benchmarks.bench_seat_drop
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from scenesit.pipeline import build_scene
from scenesit.sim import load_scene
from scenesit.sim.seat_probe import drop_on_seats

_SCAN = Path(__file__).resolve().parents[1] / "scenes" / "default" / "scan.ply"
_RADIUS = 0.08  # metres


def main() -> str:
    """Measure and return the markdown section."""
    with tempfile.TemporaryDirectory() as tmp:
        spec, seats = load_scene(build_scene(_SCAN, Path(tmp) / "scene"))
        rest = drop_on_seats(spec, seats.seats, radius=_RADIUS)
    rows = ["| seat | kind | seat height (m) | capsule bottom at rest (m) | difference (cm) | off-center (cm) |",
            "|---|---|---|---|---|---|"]
    diffs = rest.bottom - np.array([seat.height for seat in seats.seats])
    for seat, bottom, xy, diff in zip(seats.seats, rest.bottom, rest.xy, diffs):
        rows.append(f"| {seat.id} | {seat.kind} | {seat.height:.3f} | {bottom:.3f} | {100 * diff:+.1f} | "
                    f"{100 * np.linalg.norm(xy - seat.center[:2]):.1f} |")
    return "\n".join([
        "## A capsule dropped on every detected seat (default room)", "",
        "Command: `.venv/bin/python -m benchmarks.bench_seat_drop`. Capsule radius 8 cm across the seat, "
        "25 kg, dropped from 30 cm, 2 s of physics at 240 Hz.", "",
        *rows, "",
        f"{sum(abs(d) <= 0.03 for d in diffs)} of {len(diffs)} seats hold it within 3 cm of the seat height "
        f"({100 * min(diffs):+.1f} to {100 * max(diffs):+.1f} cm; the collision solid's top lies up to one 2 cm "
        "cell above the scanned surface).", ""])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("seat_drop", main())
