"""Damaged and dirty files: truncated, miscounted, corrupt bytes, absurd points.

A seeded fuzz over every loader: a mutated file is either read (whole, or in part with a
warning) or refused with one ``InputError`` line; never a traceback, never a silent partial scan.
"""
from __future__ import annotations

import logging
import re
import subprocess
import sys

import numpy as np
import open3d as o3d
import pytest
import trimesh

from scenesit.errors import InputError
from scenesit.reconstruct import load_scan, prepare
from conftest import sample_room

N = 600
"""Points of the fuzzed point clouds (small: a few hundred mutations stay fast)."""


def _write_points(path, points, colors) -> None:
    suffix, name = path.suffix, path.name
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.colors = o3d.utility.Vector3dVector(colors)
    if suffix == ".ply":
        assert o3d.io.write_point_cloud(str(path), pcd, write_ascii="ascii" in name)
    elif suffix == ".pcd":
        assert o3d.io.write_point_cloud(str(path), pcd, write_ascii="ascii" in name, compressed="zip" in name)
    elif suffix in (".xyz", ".txt"):
        np.savetxt(path, np.hstack([points, np.round(colors * 255)]) if suffix == ".txt" else points)
    elif suffix == ".npy":
        np.save(path, np.hstack([points, colors]))
    elif suffix == ".npz":
        (np.savez_compressed if "zip" in name else np.savez)(path, points=points, colors=colors)


def _write_mesh(path) -> int:
    mesh = trimesh.creation.icosphere(subdivisions=3)
    mesh.export(path, **({"encoding": "ascii"} if "ascii" in path.name else {}))
    return len(mesh.vertices)


POINT_FILES = ("ascii.ply", "binary.ply", "ascii.pcd", "binary.pcd", "zip.pcd", "a.xyz", "b.txt", "c.npy",
               "d.npz", "zip.npz")
MESH_FILES = ("mesh_ascii.ply", "mesh.ply", "mesh.obj", "mesh.glb")
_NO_COUNT = (".xyz", ".txt", ".obj")  # formats that declare no count: a cut at a line end is undetectable


@pytest.fixture(scope="module")
def originals(tmp_path_factory):
    """{file name: (bytes, number of points)} of every format, written by the usual writers."""
    d = tmp_path_factory.mktemp("originals")
    rng = np.random.default_rng(0)
    points, colors = rng.uniform(-2, 2, (N, 3)), rng.uniform(0, 1, (N, 3))
    out = {}
    for name in POINT_FILES:
        _write_points(d / name, points, colors)
        out[name] = ((d / name).read_bytes(), N)
    for name in MESH_FILES:
        n = _write_mesh(d / name)
        out[name] = ((d / name).read_bytes(), n)
    return out


def _mutations(data: bytes, rng: np.random.Generator):
    """(kind, mutated bytes): truncations, corrupt bytes, mutated headers, wrong counts."""
    head = min(len(data), max(64, data.find(b"end_header") + 12, data.find(b"DATA") + 20))
    for _ in range(4):
        yield "truncate", data[:int(rng.integers(1, len(data)))]
    yield "truncate", data[:len(data) - 1]
    for _ in range(3):
        b = bytearray(data)
        for i in rng.integers(0, len(b), size=int(rng.integers(1, 8))):
            b[i] = int(rng.integers(0, 256))
        yield "corrupt", bytes(b)
    for _ in range(2):
        b = bytearray(data)
        i = int(rng.integers(0, head))
        b[i] = int(rng.choice(list(b"019 \nxX.-")))
        yield "header", bytes(b)
    digits = [i for i in range(head) if chr(data[i]).isdigit()]
    for _ in range(2):
        if digits:
            b = bytearray(data)
            i = int(rng.choice(digits))
            b[i] = ord(str((int(chr(b[i])) + int(rng.integers(1, 9))) % 10))
            yield "count", bytes(b)


@pytest.mark.parametrize("name", POINT_FILES + MESH_FILES)
def test_fuzzed_files_fail_cleanly_or_say_so(tmp_path, originals, name, caplog):
    data, n = originals[name]
    rng = np.random.default_rng(sum(map(ord, name)))
    path = tmp_path / name
    for k, (kind, mutated) in enumerate(_mutations(data, rng)):
        path.write_bytes(mutated)
        for allow_partial in (False, True):
            caplog.clear()
            with caplog.at_level(logging.WARNING):
                try:
                    scan = load_scan(path, allow_partial=allow_partial)
                except InputError as exc:
                    assert "\n" not in str(exc) and str(path) in str(exc), (kind, k, str(exc))
                    continue
                # anything but InputError propagates: a traceback fails the test
            noted = any(w in caplog.text for w in ("truncated", "miscounted", "dropped"))
            if len(scan.points) < n and not noted:
                at_line_end = mutated.endswith(b"\n") and path.suffix in _NO_COUNT
                assert at_line_end, \
                    f"{name} mutation {k} ({kind}): {len(scan.points)} of {n} points read silently"
            if kind == "truncate" and not allow_partial and len(mutated) < len(data) and not noted:
                assert len(scan.points) == n or path.suffix in _NO_COUNT, f"{name} mutation {k}: silent cut"


@pytest.mark.parametrize("name", ["binary.ply", "ascii.ply", "binary.pcd", "ascii.pcd", "c.npy", "d.npz"])
def test_truncated_file_says_how_many_points_were_read(tmp_path, originals, name, caplog):
    data, n = originals[name]
    path = tmp_path / name
    path.write_bytes(data[:len(data) - len(data) // 3])
    with pytest.raises(InputError, match=r"read \d+ of 600 |at most \d+ of 600 rows") as err:
        load_scan(path)
    assert "\n" not in str(err.value)
    if name == "d.npz":
        return  # a cut zip has lost its directory: the count is reported, the data is not read
    with caplog.at_level(logging.WARNING):
        scan = load_scan(path, allow_partial=True)
    assert 0 < len(scan.points) < n and "using what was read" in caplog.text


def test_more_data_than_declared_is_a_wrong_count(tmp_path, originals):
    data, _ = originals["binary.ply"]
    path = tmp_path / "short_count.ply"
    path.write_bytes(data.replace(b"element vertex 600", b"element vertex 500"))
    with pytest.raises(InputError, match="bytes follow the 500 vertices the header declares"):
        load_scan(path)


@pytest.fixture(scope="module")
def dirty_room(tmp_path_factory, room_mesh):
    """A 40k-point box room as a binary PLY with 0.2 % of its points set to +-1e30 (float32)."""
    points, colors, _ = sample_room(room_mesh, 40_000, np.random.default_rng(3))
    rng = np.random.default_rng(4)
    bad = rng.choice(len(points), 80, replace=False)
    points[bad] = rng.choice([-1e30, 1e30], size=(80, 3))
    points[bad[:10]] = [[1e4, -3e4, 2e4]]  # and a few stray returns kilometres away
    path = tmp_path_factory.mktemp("dirty") / "dirty.ply"
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float32).astype(np.float64)))
    pcd.colors = o3d.utility.Vector3dVector(colors)
    assert o3d.io.write_point_cloud(str(path), pcd)
    return path


def test_absurd_points_are_dropped_with_a_note(dirty_room, caplog):
    with caplog.at_level(logging.WARNING):
        world = prepare(dirty_room)
    assert "dropped 80 of 40000 points" in caplog.text and "far outside" in caplog.text
    assert abs(world.up_input[2]) > 0.999 and np.abs(world.points).max() < 10


def test_cli_truncated_is_one_line_exit_2_and_allow_partial_reads_it(tmp_path, room_points):
    points, colors, _ = room_points
    path = tmp_path / "cut.ply"
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    pcd.colors = o3d.utility.Vector3dVector(colors)
    assert o3d.io.write_point_cloud(str(path), pcd)
    data = path.read_bytes()
    path.write_bytes(data[:len(data) * 3 // 4])
    cmd = [sys.executable, "-m", "scenesit.cli", "reconstruct", str(path), "--out", str(tmp_path / "m.ply"), "--json"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.stderr
    assert re.search(r"read 4\d{4} of 60000 points \(vertices\) the header declares", res.stderr), res.stderr
    assert not (tmp_path / "m.ply").exists()
    res = subprocess.run(cmd + ["--allow-partial"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "note:" in res.stderr and "of 60000 points" in res.stderr and (tmp_path / "m.ply").exists()
