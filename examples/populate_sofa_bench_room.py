"""Generate a room with a sofa and a bench, scan it, and fill it with people who sit down.

    .venv/bin/python examples/populate_sofa_bench_room.py [--seed S] [--realism easy|hard] [--out DIR]

The generator (``scenesit.synth``) is searched from ``--seed`` for the first room holding both a sofa
and a bench; ``make_room`` writes its simulated scan (the same as ``scenesit make-room``), and
``scenesit.populate_room`` reconstructs that scan (nothing of the generator's truth is used) and
simulates one person per detected seat. Sofa and bench places are seats of their own.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import scenesit
from scenesit.synth.export import make_room
from scenesit.synth.rooms import generate_room

_ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Find a room, scan it, populate it, print the outcomes."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="first generator seed to try")
    parser.add_argument("--realism", choices=("easy", "hard"), default="easy")
    parser.add_argument("--out", default=str(_ROOT / "runs" / "example_sofa_bench"))
    parser.add_argument("--no-video", action="store_true")
    args = parser.parse_args()
    seed = next(s for s in range(args.seed, args.seed + 1000)
                if {"sofa", "bench"} <= {p.kind for p in generate_room(s, args.realism).pieces})
    out = Path(args.out)
    scan = make_room(seed, out / "room", realism=args.realism) / "scan.ply"
    print(f"room seed {seed}: scan {scan}")
    report = scenesit.populate_room(scan, out / "populated", controller="scripted", video=not args.no_video,
                                    force=True, progress=True)
    for p in report.people:
        print(p.summary())
    print(f"{report.seated} of {len(report.people)} seated; open {out / 'populated' / 'report.html'}")


if __name__ == "__main__":
    main()
