"""`scenesit build-scene` end to end on a bundled room: the scene loads in plain MuJoCo, every
detected seat holds a dropped capsule at its height, bad inputs give one line and no folder."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh

from scenesit.sim.scene_io import load_scene
from scenesit.sim.seat_probe import drop_on_seats

_ROOT = Path(__file__).resolve().parents[1]
_DEFAULT_SCAN = _ROOT / "scenes" / "default" / "scan.ply"


def _cli(*args: str, cache: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, SCENESIT_CACHE=str(cache), OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "scenesit.cli", *args], capture_output=True, text=True,
                          env=env, timeout=600)


@pytest.fixture(scope="module")
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.fixture(scope="module")
def small_scan(tmp_path_factory) -> Path:
    """100k points of the bundled default room's scan."""
    scan = trimesh.load(_DEFAULT_SCAN)
    pick = np.random.default_rng(0).choice(len(scan.vertices), 100_000, replace=False)
    path = tmp_path_factory.mktemp("scan") / "room.ply"
    trimesh.PointCloud(scan.vertices[pick], colors=scan.colors[pick]).export(path)
    return path


@pytest.fixture(scope="module")
def built(small_scan, cache, tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("build") / "scene"
    return out, _cli("build-scene", str(small_scan), "--out", str(out), cache=cache)


def test_build_scene_writes_a_scene_that_loads_in_plain_mujoco(built):
    out, proc = built
    assert proc.returncode == 0, proc.stderr
    assert "scene.xml" in proc.stdout and "seats" in proc.stdout
    assert {p.name for p in out.iterdir()} == {"scene.xml", "meshes", "seats.json", "manifest.json"}
    model = mujoco.MjModel.from_xml_path(str(out / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=240)
    assert not any(w.number for w in data.warning)
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest["timings_s"]) >= {"prepare", "detect", "solids", "decompose", "visual mesh", "assemble"}
    assert manifest["versions"]["mujoco"] == mujoco.__version__
    for obj in manifest["objects"]:
        assert obj["hulls"] == len(obj["hull_files"]) >= 1
        assert all((out / f).is_file() for f in obj["hull_files"])
        assert model.body(obj["body"]).id > 0
    assert manifest["seats"] >= 1 and manifest["walls"] == 4


def test_capsule_rests_on_every_detected_seat(built):
    out, _ = built
    spec, seats = load_scene(out)
    assert seats.seats
    rest = drop_on_seats(spec, seats.seats)
    assert rest.warnings == 0
    for seat, bottom in zip(seats.seats, rest.bottom):
        assert bottom == pytest.approx(seat.height, abs=0.03), f"seat {seat.id} ({seat.kind})"


def test_a_room_without_seats_still_builds(cache, tmp_path):
    rng = np.random.default_rng(0)
    floor = np.c_[rng.uniform([-2, -1.5], [2, 1.5], (30000, 2)), rng.normal(0, 0.003, 30000)]
    walls = [np.c_[np.full(5000, x), rng.uniform(-1.5, 1.5, 5000), rng.uniform(0, 2.5, 5000)] for x in (-2, 2)]
    walls += [np.c_[rng.uniform(-2, 2, 5000), np.full(5000, y), rng.uniform(0, 2.5, 5000)] for y in (-1.5, 1.5)]
    scan = tmp_path / "empty.ply"
    trimesh.PointCloud(np.vstack([floor, *walls])).export(scan)
    proc = _cli("build-scene", str(scan), "--out", str(tmp_path / "scene"), cache=cache)
    assert proc.returncode == 0, proc.stderr
    assert "note: no seats found" in proc.stderr
    assert json.loads((tmp_path / "scene" / "seats.json").read_text())["seats"] == []
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "scene" / "scene.xml"))
    assert model.geom("wall_0").size[2] > 0.9  # walls stand, a person cannot step out


def _bad_inputs(tmp: Path) -> list[tuple[list[str], str]]:
    ball = trimesh.creation.icosphere(subdivisions=5).vertices * 0.5 + [0, 0, 2]
    trimesh.PointCloud(ball).export(tmp / "nofloor.ply")
    (tmp / "garbage.ply").write_text("this is not a ply file\n")
    (tmp / "a_file").write_text("x")
    return [([str(tmp / "missing.ply")], "no such file"),
            ([str(tmp / "garbage.ply")], "not a PLY"),
            ([str(tmp / "nofloor.ply")], "no floor"),
            ([str(tmp / "nofloor.ply"), "--units", "furlongs"], "units")]


@pytest.mark.parametrize("case", range(4))
def test_bad_input_is_one_line_and_leaves_nothing(case, cache, tmp_path):
    args, message = _bad_inputs(tmp_path)[case]
    out = tmp_path / "scene"
    proc = _cli("build-scene", *args, "--out", str(out), cache=cache)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert lines[0].startswith("scenesit build-scene: error:") and message in lines[0]
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".scene")]  # no temporary left


def test_out_that_is_a_file_is_refused(small_scan, cache, tmp_path):
    target = tmp_path / "a_file"
    target.write_text("keep me")
    proc = _cli("build-scene", str(small_scan), "--out", str(target), cache=cache)
    assert proc.returncode == 2 and "existing file" in proc.stderr and "Traceback" not in proc.stderr
    assert target.read_text() == "keep me"


@pytest.mark.slow
def test_dynamic_furniture_from_the_cli(small_scan, cache, tmp_path):
    proc = _cli("build-scene", str(small_scan), "--out", str(tmp_path / "scene"), "--dynamic-furniture", cache=cache)
    assert proc.returncode == 0, proc.stderr
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "scene" / "scene.xml"))
    manifest = json.loads((tmp_path / "scene" / "manifest.json").read_text())
    seating = [o for o in manifest["objects"] if o["seating"]]
    assert seating and all(not o["static"] for o in seating)
    for obj in seating:
        body = model.body(obj["body"])
        assert model.jnt_type[body.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
        assert body.mass[0] == pytest.approx(obj["mass_kg"], rel=1e-3)
