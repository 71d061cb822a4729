"""load_scan: each format round-trips; each bad input fails with one clear line."""
from __future__ import annotations

import logging

import numpy as np
import open3d as o3d
import pytest
import trimesh

from scenesit.errors import InputError
from scenesit.reconstruct import load_scan


@pytest.fixture
def cloud():
    rng = np.random.default_rng(0)
    points = rng.uniform(-1, 1, (500, 3))
    colors = rng.uniform(0, 1, (500, 3))
    normals = rng.normal(size=(500, 3))
    return points, colors, normals / np.linalg.norm(normals, axis=1, keepdims=True)


@pytest.mark.parametrize("suffix", [".ply", ".pcd"])
def test_open3d_point_formats_round_trip(tmp_path, cloud, suffix):
    points, colors, normals = cloud
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.colors = o3d.utility.Vector3dVector(colors)
    pcd.normals = o3d.utility.Vector3dVector(normals)
    path = tmp_path / f"scan{suffix}"
    assert o3d.io.write_point_cloud(str(path), pcd)
    scan = load_scan(path)
    assert scan.faces is None and scan.source == str(path)
    np.testing.assert_allclose(scan.points, points, atol=1e-6)
    np.testing.assert_allclose(scan.colors, colors, atol=1 / 255)
    np.testing.assert_allclose(scan.normals, normals, atol=1e-6)
    assert scan.points.dtype == np.float64 and scan.points.flags.c_contiguous


def test_xyz_txt_and_numpy_round_trip(tmp_path, cloud):
    points, colors, normals = cloud
    np.savetxt(tmp_path / "a.xyz", points)
    np.savetxt(tmp_path / "b.txt", np.hstack([points, np.round(colors * 255)]), delimiter=",", header="x,y,z,r,g,b")
    np.savetxt(tmp_path / "c.txt", np.hstack([points, normals]))
    np.save(tmp_path / "d.npy", np.hstack([points, colors]))
    np.savez(tmp_path / "e.npz", points=points, colors=(colors * 255).astype(np.uint8), normals=normals)
    a, b, c, d, e = (load_scan(tmp_path / n) for n in ("a.xyz", "b.txt", "c.txt", "d.npy", "e.npz"))
    for scan in (a, b, c, d, e):
        np.testing.assert_allclose(scan.points, points, atol=1e-6)
    assert a.colors is None and a.normals is None
    np.testing.assert_allclose(b.colors, colors, atol=0.5 / 255 + 1e-9)  # 0-255 read as colours
    np.testing.assert_allclose(c.normals, normals, atol=1e-6)  # signed columns read as normals
    assert c.colors is None
    np.testing.assert_allclose(d.colors, colors)
    np.testing.assert_allclose(e.colors, colors, atol=1 / 255)
    np.testing.assert_allclose(e.normals, normals)


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".glb"])
def test_mesh_formats_keep_faces(tmp_path, suffix):
    box = trimesh.creation.box(extents=[1.0, 2.0, 3.0])
    box.visual.vertex_colors = np.tile([255, 0, 0, 255], (len(box.vertices), 1)).astype(np.uint8)
    path = tmp_path / f"box{suffix}"
    box.export(path)
    scan = load_scan(path)
    assert scan.faces is not None and len(scan.faces) == 12
    loaded = trimesh.Trimesh(scan.points, scan.faces)
    assert loaded.area == pytest.approx(box.area, rel=1e-5)
    np.testing.assert_allclose(np.ptp(scan.points, axis=0), [1.0, 2.0, 3.0], atol=1e-6)
    if scan.colors is not None:  # obj keeps no vertex colour in every writer; ply and glb do
        np.testing.assert_allclose(scan.colors[0], [1.0, 0.0, 0.0], atol=1e-6)
    if suffix != ".obj":
        assert scan.colors is not None


def test_few_nan_points_are_dropped_with_a_note(tmp_path, cloud, caplog):
    points = cloud[0].copy()
    points[[3, 7], 1] = np.nan
    points[11, 0] = np.inf
    np.save(tmp_path / "few.npy", points)
    with caplog.at_level(logging.WARNING):
        scan = load_scan(tmp_path / "few.npy")
    assert len(scan.points) == 497 and np.isfinite(scan.points).all()
    assert "dropped 3 of 500 points" in caplog.text


def test_nan_mesh_vertices_drop_their_faces(tmp_path):
    plane = trimesh.creation.box(extents=[1, 1, 1]).subdivide().subdivide().subdivide()
    vertices = plane.vertices.copy()
    vertices[0] = np.nan
    np.savez(tmp_path / "m.npz", points=vertices, faces=plane.faces)
    scan = load_scan(tmp_path / "m.npz")
    assert len(scan.points) == len(vertices) - 1
    assert len(scan.faces) == len(plane.faces) - int((plane.faces == 0).any(axis=1).sum())
    assert scan.faces.max() < len(scan.points)


def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("make, message", [
    (lambda d: d / "missing.ply", "no such file"),
    (lambda d: _write(d / "scan.foo", "1 2 3\n"), "unknown scan format '.foo'; known: .ply .pcd .xyz"),
    (lambda d: _write(d / "empty.xyz", ""), "the file is empty"),
    (lambda d: _write(d / "blank.xyz", "# only a comment\n"), "no points"),
    (lambda d: _write(d / "nan.xyz", "nan 1 2\nnan 2 3\n1 2 3\n"), "2 of 3 points have NaN/inf coordinates"),
    (lambda d: _write(d / "pts.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "the mesh has no faces"),
    (lambda d: _write(d / "bad.ply", "not a ply\n"), "not a PLY file"),
    (lambda d: _write(d / "cols.xyz", "1 2\n3 4\n"), "expected an (n, 3) or (n, 6) array"),
])
def test_bad_inputs_raise_one_line(tmp_path, make, message):
    path = make(tmp_path)
    with pytest.raises(InputError) as err:
        load_scan(path)
    assert message in str(err.value) and "\n" not in str(err.value)
    assert str(path) in str(err.value)


def test_vertex_only_ply_is_a_point_cloud(tmp_path, cloud):
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud[0]))
    o3d.io.write_point_cloud(str(tmp_path / "p.ply"), pcd, write_ascii=True)
    scan = load_scan(tmp_path / "p.ply")
    assert scan.faces is None and len(scan.points) == 500
