"""Seat detection on the real scans in ``../shared/realdata/`` (skipped when absent).

``python -m benchmarks.bench_realdata`` runs ``detect`` on each file (up axis +Z and metres
given, as its README states) and reports:

- ScanNet scene0451_01 against its instance labels (the ``.npy``): for each labelled chair
  (instances 30, 43, 45, 46) the labelled seat centre is the top of its seat surface: the
  densest 2 cm height layer of the instance's points between 0.30 and 0.85 m, at the centre
  of the instance's footprint at or below that height (seat and legs, not the backrest). A
  chair is found when a detected seat lies within 15 cm (3-D) of it. A sofa place (instance
  14) is found when a detected seat lies within 15 cm of a point of the sofa's seat layer;
  places closer than 0.4 m to one another count once. A seat on the table (instance 38):
  the labelled point nearest to its centre belongs to the table.
- The three ScanNet crops, the SUN RGB-D view and the TUM RGB-D frame (colour + depth, its
  up axis found by ``prepare``): seats by kind and confidence.

None of the data is stored in the repository; only these figures are.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

_ROOT = Path(__file__).resolve().parents[2] / "shared" / "realdata"
_SCENE = _ROOT / "scannet_scene0451_01"
_CHAIRS = (30, 43, 45, 46)
_SOFA, _TABLE = 14, 38
_RADIUS = 0.15  # metres
_COMMAND = "python -m benchmarks.bench_realdata"


def labelled_seat_center(points: np.ndarray) -> np.ndarray:
    """(3,) labelled seat centre of one chair instance ((n, 3) world points, metres), see the module docstring."""
    z = points[:, 2]
    edges = np.arange(0.30, 0.87, 0.02)
    counts = np.histogram(z, edges)[0]
    top = float(edges[int(np.argmax(counts)) + 1])
    below = points[z <= top + 0.02, :2]
    lo, hi = np.percentile(below, [2, 98], axis=0)
    return np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), top])


def sofa_seat_layer(points: np.ndarray) -> np.ndarray:
    """(k, 3) points of a sofa instance's seat layer (the densest 3 cm layer between 0.30 and 0.60 m)."""
    z = points[:, 2]
    edges = np.arange(0.30, 0.62, 0.03)
    counts = np.histogram(z, edges)[0]
    i = int(np.argmax(counts))
    return points[(z >= edges[i] - 0.02) & (z <= edges[i + 1] + 0.02)]


def score_scene0451(seats, labelled: np.ndarray) -> dict:
    """Chairs found, sofa places found and seats on the table for scene0451_01.

    Args:
        seats: detected ``Seat`` list; their ``center_input`` (the file's frame, where the labels are) is
            scored, not ``center`` (the pipeline's world frame puts the floor at z = 0, this file's at 0.06 m).
        labelled: (n, 8) the labelled array (xyz, rgb, semantic id, instance id).
    """
    from scipy.spatial import cKDTree

    xyz, inst = labelled[:, :3].astype(np.float64), labelled[:, 7].astype(np.int64)
    centers = np.array([s.center_input for s in seats]).reshape(-1, 3)
    chairs = {}
    for c in _CHAIRS:
        truth = labelled_seat_center(xyz[inst == c])
        d = np.linalg.norm(centers - truth, axis=1) if len(centers) else np.array([np.inf])
        chairs[c] = (float(d.min()), truth)
    layer = sofa_seat_layer(xyz[inst == _SOFA])
    places = []
    if len(centers):
        d, _ = cKDTree(layer).query(centers, k=1)
        for i in np.flatnonzero(d <= _RADIUS):
            if all(np.linalg.norm(centers[i] - centers[j]) >= 0.4 for j in places):
                places.append(int(i))
    on_table = 0
    if len(centers):
        _, nearest = cKDTree(xyz).query(centers, k=1)
        on_table = int(np.count_nonzero(inst[nearest] == _TABLE))
    return {"chairs": chairs, "sofa_places": len(places), "on_table": on_table}


def _detect(path: Path):
    from scenesit.affordance import detect
    from scenesit.reconstruct import prepare

    world = prepare(path, up="z", units="m")
    t0 = time.perf_counter()
    detection = detect(world)
    return detection, time.perf_counter() - t0


def _kinds(seats) -> str:
    if not seats:
        return "none"
    return ", ".join(f"{s.kind} {s.height:.2f} m (conf. {s.confidence:.2f})" for s in seats)


def main() -> str:
    """Run the benchmark; returns its markdown section."""
    lines = [f"## Real scans (`{_COMMAND}`)", "",
             "Files from `../shared/realdata/` (not in the repository), up axis and units given; "
             "see the module docstring for the labelled seat centres.", ""]
    if not _ROOT.exists():
        return "\n".join(lines + [f"Skipped: {_ROOT} not present."])
    npy = _SCENE / "scene0451_01_labelled.npy"
    if npy.exists():
        detection, wall = _detect(_SCENE / "scene0451_01.ply")
        score = score_scene0451(detection.seats, np.load(npy))
        lines += [f"scene0451_01: {len(detection.seats)} seats detected, detect() {wall:.2f} s.", "",
                  "| labelled seat | nearest detected seat |", "|---|---|"]
        for c, (d, _) in score["chairs"].items():
            lines.append(f"| chair {c} | {100 * d:.1f} cm{' (found)' if d <= _RADIUS else ' (missed)'} |")
        found = sum(d <= _RADIUS for d, _ in score["chairs"].values())
        lines += [f"| sofa {_SOFA}: places within {100 * _RADIUS:.0f} cm of its seat | {score['sofa_places']} |",
                  f"| seats on the table ({_TABLE}) | {score['on_table']} |", "",
                  f"Chairs found: {found} of {len(_CHAIRS)}.", ""]
    rows = ["| file | seats | kinds (height, confidence) | detect() s |", "|---|---|---|---|"]
    for path in sorted((_ROOT / "scannet_crops").glob("*.ply")) + [_ROOT / "sunrgbd_table_and_chairs.ply"]:
        if not path.exists():
            continue
        detection, wall = _detect(path)
        rows.append(f"| {path.name} | {len(detection.seats)} | {_kinds(detection.seats)} | {wall:.2f} |")
    tum = _ROOT / "rgbd_frames" / "TUM_color.png"
    if tum.exists():
        detection, wall = _detect_tum(tum)
        rows.append(f"| {tum.name} + TUM_depth.png (one RGB-D frame, up axis found) | {len(detection.seats)} | "
                    f"{_kinds(detection.seats)} | {wall:.2f} |")
    return "\n".join(lines + rows)


def _detect_tum(color: Path):
    """``detect`` on the TUM RGB-D frame (depth / 5000 = metres, fx = fy = 525, cx 319.5, cy 239.5)."""
    from scenesit.affordance import detect
    from scenesit.reconstruct import Intrinsics, RGBDInput, prepare

    rgbd = RGBDInput(depth=color.with_name("TUM_depth.png"), intrinsics=Intrinsics.parse("525,525,319.5,239.5"),
                     depth_scale=5000.0)
    world = prepare(color, rgbd=rgbd)
    t0 = time.perf_counter()
    detection = detect(world)
    return detection, time.perf_counter() - t0


if __name__ == "__main__":
    from benchmarks.run import write_section

    text = main()
    print(text)
    write_section("realdata", text)
