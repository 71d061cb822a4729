"""Fill the bundled default room with people who walk to its seats and sit down.

    .venv/bin/python examples/populate_default_room.py [--out DIR] [--no-video]

The main job (``scenesit populate-room``) through its Python API, ``scenesit.populate_room``:
reconstruct the bundled scan, detect its seats, spawn one person per seat, simulate them with the
rule-timed hierarchy over the trained subtask policies, and write DIR/report.html, video.mp4,
report.json, one BVH per person. Prints each person's outcome.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import scenesit

_ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    """Parse arguments, populate, print the outcomes."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(_ROOT / "runs" / "example_default_room"))
    parser.add_argument("--no-video", action="store_true")
    args = parser.parse_args()
    report = scenesit.populate_room(None, args.out, controller="scripted", video=not args.no_video, force=True,
                                    progress=True)
    for p in report.people:
        print(p.summary())
    print(f"{report.seated} of {len(report.people)} seated; open {Path(args.out) / 'report.html'}")


if __name__ == "__main__":
    main()
