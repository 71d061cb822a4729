"""Room files: scan PLY round trip; make_room / `scenesit make-room` folders, determinism, one-line errors."""
import subprocess
import sys

import numpy as np
import pytest

from scenesit.schema import SeatsDocument
from scenesit.synth import make_room, write_scan_ply


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "scenesit.cli", "make-room", *args],
                          capture_output=True, text=True, timeout=120)


def test_make_room_writes_its_files_deterministically(tmp_path):
    import open3d as o3d
    import trimesh

    a = make_room(2, tmp_path / "a", n_points=20_000)
    make_room(2, tmp_path / "b", n_points=20_000)
    assert sorted(p.name for p in a.iterdir()) == ["README.md", "room.ply", "scan.ply", "truth.json"]
    assert f"scenesit make-room --seed 2 --points 20000 --out {a}" in (a / "README.md").read_text()
    for name in ("scan.ply", "room.ply", "truth.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    truth = SeatsDocument.load(a / "truth.json")
    assert truth.input == "scan.ply" and len(truth.seats) >= 1
    assert sum(o.points for o in truth.objects) > 0
    for s in truth.seats:
        np.testing.assert_allclose(s.center_input, s.center)
    cloud = o3d.io.read_point_cloud(str(a / "scan.ply"))
    assert len(cloud.points) == 20_000 and cloud.has_colors()
    mesh = trimesh.load(a / "room.ply", process=False)
    assert mesh.visual.kind == "vertex" and len(mesh.faces) > 100
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporaries left


def test_cli_make_room(tmp_path):
    out = tmp_path / "room"
    run = _cli("--seed", "4", "--out", str(out), "--points", "5000")
    assert run.returncode == 0, run.stderr
    assert "truth.json" in run.stdout and (out / "truth.json").exists()


def test_cli_bad_out_is_one_line(tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    run = _cli("--seed", "1", "--out", str(blocker / "room"), "--points", "5000")
    assert run.returncode != 0
    assert "Traceback" not in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert "is a file" in run.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]
    run = _cli("--seed", "1", "--out", str(tmp_path / "x"), "--points", "3")
    assert run.returncode != 0 and "Traceback" not in run.stderr and "points" in run.stderr
    assert not (tmp_path / "x").exists()


def test_write_scan_ply_round_trip(tmp_path, scan):
    import open3d as o3d

    path = tmp_path / "scan.ply"
    write_scan_ply(path, scan.points[:500], scan.colors[:500])
    assert b"format binary_little_endian 1.0" in path.read_bytes()[:200]
    cloud = o3d.io.read_point_cloud(str(path))
    np.testing.assert_allclose(np.asarray(cloud.points), scan.points[:500], atol=1e-5)
    np.testing.assert_allclose(np.asarray(cloud.colors) * 255, scan.colors[:500], atol=0.6)
    write_scan_ply(tmp_path / "plain.ply", scan.points[:10])
    assert len(np.asarray(o3d.io.read_point_cloud(str(tmp_path / "plain.ply")).points)) == 10
    with pytest.raises(ValueError, match="colors"):
        write_scan_ply(tmp_path / "bad.ply", scan.points[:10], scan.colors[:5])
    assert not (tmp_path / "bad.ply").exists()
