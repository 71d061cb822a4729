"""Where a dropped pelvis-like capsule comes to rest on each detected seat of the default room.

The scene is what ``scenesit build-scene scenes/default/scan.ply`` makes (300k points). For
each detected seat a capsule (radius 8 cm, lying across the seat, 25 kg, rolling friction) is
dropped from 30 cm above the seat center; after 2 s of physics its bottom's height is compared
with the seat height. ``tests/test_pipeline.py`` asserts the same within 3 cm on a 100k-point
subsample; this reports the numbers.

    .venv/bin/python -m benchmarks.bench_seat_drop
"""
from __future__ import annotations

import tempfile
from pathlib import Path

import mujoco
import numpy as np

from scenesit.conventions import CONTACT_HUMAN
from scenesit.pipeline import build_scene
from scenesit.sim import load_scene

_SCAN = Path(__file__).resolve().parents[1] / "scenes" / "default" / "scan.ply"
_RADIUS = 0.08  # metres


def main() -> str:
    """Measure and return the markdown section."""
    with tempfile.TemporaryDirectory() as tmp:
        spec, seats = load_scene(build_scene(_SCAN, Path(tmp) / "scene"))
        for seat in seats.seats:
            half = float(np.clip(seat.size[0] / 2 - 0.05 - _RADIUS, 0.01, 0.12))
            side = np.cross([0.0, 0.0, 1.0], seat.forward)
            body = spec.worldbody.add_body(name=f"probe_{seat.id}", pos=seat.center + [0, 0, _RADIUS + 0.3])
            body.add_freejoint()
            geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[_RADIUS, 0.12, 0], mass=25.0,
                                 fromto=np.r_[-half * side, half * side])
            geom.contype, geom.conaffinity = CONTACT_HUMAN
            geom.condim, geom.friction = 6, [1.0, 0.02, 0.02]
        model = spec.compile()
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data, nstep=int(2.0 / model.opt.timestep))
    rows = ["| seat | kind | seat height (m) | capsule bottom at rest (m) | difference (cm) | off-center (cm) |",
            "|---|---|---|---|---|---|"]
    diffs = []
    for seat in seats.seats:
        pos = data.body(f"probe_{seat.id}").xpos
        diff = pos[2] - _RADIUS - seat.height
        diffs.append(diff)
        rows.append(f"| {seat.id} | {seat.kind} | {seat.height:.3f} | {pos[2] - _RADIUS:.3f} | {100 * diff:+.1f} | "
                    f"{100 * np.linalg.norm(pos[:2] - seat.center[:2]):.1f} |")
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
