"""Seat detection: synth rooms, single seats of every style, sofas, frames, the CLI, real data."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from scenesit.affordance import MatchResult, detect, detect_seats, match_seats, object_labels, seats_document
from scenesit.conventions import apply_transform, n_places
from scenesit.synth import CHAIR_STYLES_HELDOUT, CHAIR_STYLES_TRAIN, make_chair, make_piece, perturb_frame
from scenesit.synth import write_scan_ply

_ROOM_SEEDS = (720, 721, 722)  # rooms no other test module (nor the benchmark) uses
_REAL = Path(__file__).resolve().parents[3] / "shared" / "realdata" / "sunrgbd_table_and_chairs.ply"


def _score(room, scan, detection) -> MatchResult:
    labels = object_labels({s.id: s.point_indices for s in detection.segments}, scan.labels)
    return match_seats(detection.seats, room.seats, labels)


def test_synth_rooms_recall_and_precision(synth_room, make_world):
    total = MatchResult()
    for seed in _ROOM_SEEDS:
        room, scan = synth_room(seed)
        total.add(_score(room, scan, detect(make_world(scan.points))))
    assert total.n_true >= 8
    assert total.recall >= 0.95, f"missed {[(s.kind, s.object_id) for s in total.missed]}"
    assert total.precision >= 0.95, f"spurious {[(s.kind, s.object_id) for s in total.spurious]}"


def _single(piece, make_world, make_floor, *, n=60_000):
    """Detection on a mesh: the piece on a floor whose centre lies 2 m ahead (+X) of it."""
    mesh = trimesh.util.concatenate([piece.mesh, make_floor((2.0, 0.0), (5.0, 4.0))])
    return detect(make_world(mesh.vertices, faces=mesh.faces))


@pytest.mark.parametrize("style", CHAIR_STYLES_TRAIN + CHAIR_STYLES_HELDOUT)
def test_every_chair_style_is_found(style, make_world, make_floor):
    piece = make_chair(style, np.random.default_rng(7))
    detection = _single(piece, make_world, make_floor)
    result = match_seats(detection.seats, piece.seats, {s.id: piece.id for s in detection.segments})
    assert result.n_matched == len(piece.seats) == len(detection.seats), \
        f"{style}: {[(s.center.round(3), s.forward.round(2)) for s in detection.seats]}"
    assert all(s.has_backrest == t.has_backrest for s, t in zip(detection.seats, piece.seats))


@pytest.mark.parametrize("places", (2, 3))
def test_sofa_gives_one_seat_per_place(places, make_world, make_floor):
    piece = make_piece("sofa", np.random.default_rng(places), places=places)
    detection = _single(piece, make_world, make_floor)
    assert len(detection.seats) == places == n_places(detection.seats[0].size[0] * places)
    result = match_seats(detection.seats, piece.seats, {s.id: piece.id for s in detection.segments})
    assert result.n_matched == places
    assert {s.kind for s in detection.seats} == {"sofa"}


def test_tables_and_shelves_are_not_seats(make_world, make_floor):
    rng = np.random.default_rng(3)
    parts = [make_piece("table", rng).moved((0.0, 0.0), 0.3), make_piece("table", rng).moved((2.0, 1.0), 0.0),
             make_piece("shelf", rng).moved((-1.5, -1.5), 0.0)]
    mesh = trimesh.util.concatenate([p.mesh for p in parts] + [make_floor((0.0, 0.0), (6.0, 6.0))])
    detection = detect(make_world(mesh.vertices, faces=mesh.faces))
    assert detection.seats == []
    assert {o.kind for o in detection.objects} <= {"table", "shelf", "other"}
    assert sum(o.kind == "table" for o in detection.objects) == 2


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "scenesit.cli", "detect-seats", *args],
                          capture_output=True, text=True, timeout=120)


def test_cli_room_without_seats(tmp_path, make_floor):
    rng = np.random.default_rng(4)
    table = make_piece("table", rng)
    mesh = trimesh.util.concatenate([table.mesh, make_floor((0.0, 0.0), (4.0, 4.0))])
    pts, _ = trimesh.sample.sample_surface(mesh, 60_000, seed=2)
    path = tmp_path / "bare.ply"
    write_scan_ply(path, pts)
    out = _cli(str(path), "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["seats"] == [] and doc["input"] == str(path)
    assert out.stderr.strip() == "scenesit detect-seats: no seats found in bare.ply"


def test_perturbed_frame_maps_back(tmp_path, synth_room):
    room, scan = synth_room(_ROOM_SEEDS[0])
    pts_in, input_to_world = perturb_frame(scan.points, np.random.default_rng(5), up="y", units="mm",
                                           tilt_deg=2.0)
    path = tmp_path / "room_mm.ply"
    write_scan_ply(path, pts_in)
    out = _cli(str(path), "--json", "--up", "y", "--units", "mm")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    to_world = np.asarray(doc["input_to_world"])
    truth_in = apply_transform(np.array([s.center for s in room.seats]), np.linalg.inv(input_to_world))
    found = 0
    for seat in doc["seats"]:
        center_in = np.asarray(seat["center_input"])
        assert np.allclose(apply_transform(center_in, to_world)[0], seat["center"], atol=1e-3)
        found += np.min(np.linalg.norm(truth_in - center_in, axis=1)) < 100.0  # mm
    # Through the file pipeline (gravity alignment of a tilted, mm, Y-up scan) one miss is allowed.
    assert found >= len(room.seats) - 1
    assert len(doc["seats"]) <= len(room.seats) + 1


def test_detect_seats_reads_files_and_worldscans(tmp_path, synth_room, make_world):
    room, scan = synth_room(_ROOM_SEEDS[1])
    path = tmp_path / "scan.ply"
    write_scan_ply(path, scan.points)
    from_file = detect_seats(path)
    from_world = detect_seats(make_world(scan.points))
    assert abs(len(from_file) - len(room.seats)) <= 1 and abs(len(from_world) - len(room.seats)) <= 1
    doc = seats_document(detect(make_world(scan.points)), "scan.ply")
    assert json.loads(doc.dumps())["seats"][0]["center_input"] == json.loads(doc.dumps())["seats"][0]["center"]


@pytest.mark.parametrize("name, content, message", [
    ("empty.ply", b"", "empty.ply"),
    ("room.abc", b"1 2 3\n", "unknown scan format"),
])
def test_cli_bad_input_is_one_line(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_bytes(content)
    out = _cli(str(path))
    assert out.returncode != 0
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert out.stdout == ""


@pytest.mark.skipif(not _REAL.exists(), reason=f"real scan not present at {_REAL}")
def test_real_scan_no_table_top_seat():
    seats = detect_seats(_REAL)
    assert all(s.height <= 0.65 for s in seats), [(s.kind, s.center.round(2)) for s in seats]


def _boxes(specs) -> trimesh.Trimesh:
    """One mesh of axis-aligned boxes, each (x0, y0, z0, x1, y1, z1) in metres."""
    parts = []
    for x0, y0, z0, x1, y1, z1 in specs:
        part = trimesh.creation.box(extents=(x1 - x0, y1 - y0, z1 - z0))
        part.apply_translation(((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2))
        parts.append(part)
    return trimesh.util.concatenate(parts)


def test_shelf_board_at_seat_height_under_another_board_is_no_seat(make_world, make_floor):
    """Two boards between side panels 1.3 m high: the lower one (at seat height) is a shelf's, not a bench."""
    shelf = _boxes([(0.0, -0.45, 0.0, 0.35, -0.43, 1.3), (0.0, 0.43, 0.0, 0.35, 0.45, 1.3),
                    (0.0, -0.43, 0.43, 0.35, 0.43, 0.45), (0.0, -0.43, 0.85, 0.35, 0.43, 0.87)])
    mesh = trimesh.util.concatenate([shelf, make_floor((1.5, 0.0), (4.0, 4.0))])
    detection = detect(make_world(mesh.vertices, faces=mesh.faces))
    assert detection.seats == [], [(s.kind, s.center.round(2)) for s in detection.seats]
    assert [o.kind for o in detection.objects] == ["shelf"]
    # The same lower board with open space above it stays a seat (a bench between two high side panels).
    bench = _boxes([(0.0, -0.45, 0.0, 0.35, -0.43, 1.3), (0.0, 0.43, 0.0, 0.35, 0.45, 1.3),
                    (0.0, -0.43, 0.43, 0.35, 0.43, 0.45)])
    mesh = trimesh.util.concatenate([bench, make_floor((1.5, 0.0), (4.0, 4.0))])
    assert len(detect(make_world(mesh.vertices, faces=mesh.faces)).seats) >= 1
