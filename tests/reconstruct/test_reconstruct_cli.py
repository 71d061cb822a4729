"""`scenesit reconstruct`: writes a mesh; each bad input is one stderr line, exit 2, no output."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from conftest import rotation_y_up

_SCENESIT = str(Path(sys.executable).with_name("scenesit"))


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    return subprocess.run([_SCENESIT, "reconstruct", *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=300)


def _write_cloud(path: Path, points: np.ndarray, colors: np.ndarray | None = None) -> Path:
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if colors is not None:
        pcd.colors = o3d.utility.Vector3dVector(colors)
    assert o3d.io.write_point_cloud(str(path), pcd)
    return path


def test_reconstruct_writes_a_coloured_mesh(tmp_path, room_points):
    points, colors, _ = room_points
    scan = _write_cloud(tmp_path / "room.ply", (points[:30_000] @ rotation_y_up().T) * 100.0, colors[:30_000])
    out = tmp_path / "out" / "mesh.ply"
    result = _run(str(scan), "--out", str(out), "--method", "bpa", "--target-faces", "20000", "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert 1000 < summary["faces"] <= 20000
    transform = np.array(summary["input_to_world"])
    np.testing.assert_allclose(transform[:3, :3], 0.01 * np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]), atol=2e-4)
    mesh = o3d.io.read_triangle_mesh(str(out))
    assert len(mesh.triangles) == summary["faces"] and mesh.has_vertex_colors()
    z = np.asarray(mesh.vertices)[:, 2]
    assert -0.03 < z.min() and z.max() < 2.55  # metres, floor at 0
    assert sorted(p.name for p in out.parent.iterdir()) == ["mesh.ply"]  # no temporaries left


def _sphere(folder: Path) -> Path:
    """A lone ball: no floor anywhere."""
    rng = np.random.default_rng(0)
    p = rng.normal(size=(5000, 3))
    return _write_cloud(folder / "ball.ply", 0.4 * p / np.linalg.norm(p, axis=1, keepdims=True))


@pytest.mark.parametrize("make, extra, message", [
    (lambda d: d / "missing.ply", (), "missing.ply: no such file"),
    (lambda d: _touch(d / "scan.stl", "solid x\n"), (), "unknown scan format '.stl'; known: .ply .pcd"),
    (lambda d: _touch(d / "empty.ply", ""), (), "empty.ply: the file is empty"),
    (lambda d: _touch(d / "nan.xyz", "nan 0 0\n1 1 1\nnan nan nan\n"), (), "2 of 3 points have NaN/inf"),
    (lambda d: _touch(d / "verts.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), (), "verts.obj: the mesh has no faces"),
    (_sphere, (), "no floor found"),
    (_sphere, ("--up", "y"), "normal near +Y"),
])
def test_bad_input_is_one_line_and_no_output(tmp_path, make, extra, message):
    scan = make(tmp_path)
    out = tmp_path / "out" / "mesh.ply"
    result = _run(str(scan), "--out", str(out), *extra, cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert lines[0].startswith("scenesit reconstruct: error: ") and message in lines[0]
    assert not out.exists() and (not out.parent.exists() or not any(out.parent.iterdir()))


def test_output_must_be_ply(tmp_path):
    result = _run(str(tmp_path / "any.ply"), "--out", str(tmp_path / "mesh.obj"), cwd=tmp_path)
    assert result.returncode == 2 and "mesh.obj: the output mesh should be a .ply file" in result.stderr


def _touch(path: Path, text: str) -> Path:
    path.write_text(text)
    return path
