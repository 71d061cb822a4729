"""Scene assembly: the spec compiles and steps cleanly, seats hold a dropped capsule, dynamic
furniture is free with its mass, the folder loads in plain MuJoCo and back as a spec."""
from __future__ import annotations

import os

import mujoco
import numpy as np
import pytest
import trimesh

from scenesit.affordance.decompose import decompose
from scenesit.affordance.repair import repair_mesh
from scenesit.conventions import CONTACT_DYNAMIC, CONTACT_HUMAN, CONTACT_NONE, CONTACT_WORLD, SIM_DT
from scenesit.errors import InputError
from scenesit.schema import SceneObject, SeatsDocument
from scenesit.sim.scene import SceneBody, build_scene_spec
from scenesit.sim.scene_io import load_scene, write_scene
from scenesit.sim.walls import WallParams, fit_boundary, walls_from_boundary
from scenesit.synth import make_chair


@pytest.fixture(scope="module")
def furniture(tmp_path_factory):
    """(bodies, seats, room.ply path, walls): a chair and a bench in a 4 x 3 m room."""
    cache = tmp_path_factory.mktemp("coacd")
    rng = np.random.default_rng(7)
    pieces = [make_chair("plain", rng).moved([0.8, 0.3], 0.4, piece_id=0),
              make_chair("bench", rng).moved([-0.9, -0.5], -1.2, piece_id=1)]
    bodies, seats = [], []
    for piece in pieces:
        solid = repair_mesh(piece.mesh)
        bodies.append(SceneBody(name=f"object_{piece.id}", kind=piece.kind, hulls=decompose(solid, cache_dir=cache),
                                mass=5.0 + 10 * piece.id, seating=True))
        seats += piece.seats
    for k, seat in enumerate(seats):
        seat.id = k
    rng = np.random.default_rng(0)
    floor = np.c_[rng.uniform([-2, -1.5], [2, 1.5], (4000, 2)), np.zeros(4000)]
    walls = walls_from_boundary(fit_boundary(floor, np.empty((0, 3))))
    room = trimesh.creation.box(bounds=[[-2, -1.5, -0.01], [2, 1.5, 0.0]])
    room.visual.vertex_colors = np.tile([180, 150, 120, 255], (len(room.vertices), 1))
    ply = tmp_path_factory.mktemp("room") / "room.ply"
    room.export(ply)
    return bodies, seats, ply, walls


def _add_probe(spec: mujoco.MjSpec, name: str, seat, *, radius: float = 0.08) -> None:
    """A pelvis-like horizontal capsule (humanoid contact bits) across a seat, 10 cm narrower
    than the seat, above its center and clear of armrests."""
    half = float(np.clip(seat.size[0] / 2 - 0.05 - radius, 0.01, 0.12))
    body = spec.worldbody.add_body(name=name, pos=seat.center + [0, 0, radius + 0.3])
    body.add_freejoint()
    side = np.cross([0.0, 0.0, 1.0], seat.forward)  # capsule axis across the seat
    geom = body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[radius, 0.12, 0.0], mass=25.0,
                         fromto=np.r_[-half * side, half * side])
    geom.contype, geom.conaffinity = CONTACT_HUMAN


def _rest_heights(spec: mujoco.MjSpec, seats, seconds: float = 2.0) -> list[float]:
    """Drop one probe per seat; the height of each probe's bottom after ``seconds``."""
    for seat in seats:
        _add_probe(spec, f"probe_{seat.id}", seat)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(seconds / model.opt.timestep))
    assert not any(w.number for w in data.warning), "MuJoCo warnings while dropping probes"
    return [float(data.body(f"probe_{s.id}").xpos[2] - 0.08) for s in seats]


def test_spec_compiles_and_steps_one_second_without_warnings(furniture):
    bodies, _, ply, walls = furniture
    model = build_scene_spec(bodies, room_visual=ply, walls=walls).compile()
    assert model.opt.timestep == pytest.approx(SIM_DT)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(1.0 / SIM_DT))
    assert not any(w.number for w in data.warning)
    names = {model.geom(i).name for i in range(model.ngeom)}
    assert {"floor", "room_visual", "wall_0", "wall_3", "object_0_hull_0", "object_1_hull_0"} <= names
    assert model.geom("floor").type == mujoco.mjtGeom.mjGEOM_PLANE and model.geom("floor").pos[2] == 0.0
    assert model.geom("room_visual").group == 2
    allowed = {CONTACT_WORLD, CONTACT_DYNAMIC, CONTACT_NONE}
    assert {(int(model.geom_contype[i]), int(model.geom_conaffinity[i])) for i in range(model.ngeom)} <= allowed
    assert model.nq == 0  # static furniture by default


def test_capsule_rests_on_every_seat_at_seat_height(furniture):
    bodies, seats, ply, walls = furniture
    heights = _rest_heights(build_scene_spec(bodies, room_visual=ply, walls=walls), seats)
    for seat, z in zip(seats, heights):
        assert z == pytest.approx(seat.height, abs=0.03), f"seat {seat.id}"


def test_dynamic_furniture_is_free_with_its_mass(furniture):
    bodies, seats, _, walls = furniture
    model = build_scene_spec(bodies, walls=walls, dynamic_furniture=True).compile()
    for body in bodies:
        b = model.body(body.name)
        assert model.jnt_type[b.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
        assert b.mass[0] == pytest.approx(body.mass, rel=1e-6)
    hull = model.geom("object_0_hull_0")
    assert (int(hull.contype[0]), int(hull.conaffinity[0])) == CONTACT_DYNAMIC
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=int(1.0 / SIM_DT))  # furniture settles, does not sink or fly
    for body in bodies:
        assert abs(data.body(body.name).cvel[3:]).max() < 0.05
        assert data.body(body.name).xpos[2] == pytest.approx(model.body(body.name).pos[2], abs=0.02)


def test_written_scene_loads_in_plain_mujoco_and_back_as_a_spec(furniture, tmp_path, monkeypatch):
    bodies, seats, ply, walls = furniture
    doc = SeatsDocument(input="room.ply", seats=seats,
                        objects=[SceneObject(id=0, kind="chair", bbox_min=[0, 0, 0], bbox_max=[1, 1, 1])])
    out = write_scene(build_scene_spec(bodies, room_visual=ply, walls=walls), tmp_path / "scene", doc, {"k": 1})
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "meshes", "scene.xml", "seats.json"]
    meshes = {p.name for p in (out / "meshes").iterdir()}
    assert {"room_visual.ply", "room_visual.obj", "object_0_hull_0.stl"} <= meshes
    assert trimesh.load(out / "meshes" / "room_visual.ply").visual.vertex_colors[0, 0] == 180  # colours kept
    model = mujoco.MjModel.from_xml_path(str(out / "scene.xml"))
    assert model.nmesh == len(meshes) - 1  # every file but the PLY copy is an asset

    monkeypatch.chdir(tmp_path.parent)  # relative mesh paths must not depend on the caller's folder
    spec, loaded = load_scene(out)
    np.testing.assert_allclose([s.center for s in loaded.seats], [s.center for s in seats], atol=1e-4)
    heights = _rest_heights(spec, loaded.seats[:1])  # humanoid-like bodies can be added and compiled
    assert heights[0] == pytest.approx(loaded.seats[0].height, abs=0.03)


def test_write_scene_leaves_nothing_on_failure(furniture, tmp_path):
    bodies, _, _, _ = furniture
    spec = build_scene_spec(bodies)
    spec.worldbody.add_geom(name="broken", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="no_such_mesh")
    with pytest.raises(Exception):
        write_scene(spec, tmp_path / "scene", SeatsDocument(input="x"), {})
    assert os.listdir(tmp_path) == []
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="existing file"):
        write_scene(build_scene_spec(bodies), tmp_path / "file", SeatsDocument(input="x"), {})


def test_load_scene_of_a_missing_folder(tmp_path):
    with pytest.raises(InputError, match="not a scene folder"):
        load_scene(tmp_path / "nope")


def test_a_body_without_volume_is_refused():
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    with pytest.raises(InputError, match="object_5 has no convex hull"):
        build_scene_spec([SceneBody(name="object_5", kind="chair", hulls=[flat])])


def test_walls_enclose_a_turned_rectangle():
    rng = np.random.default_rng(1)
    local = rng.uniform([-2.5, -1.5], [2.5, 1.5], (5000, 2))
    yaw = 0.3
    c, s = np.cos(yaw), np.sin(yaw)
    xy = local @ np.array([[c, s], [-s, c]]) + [1.0, 2.0]
    walls_pts = np.c_[xy, rng.uniform(0, 2.6, 5000)]
    boundary = fit_boundary(np.c_[xy, np.zeros(5000)], walls_pts)
    assert sorted(boundary.half_size) == pytest.approx([1.5, 2.5], abs=0.05)
    assert np.cos(4 * (boundary.yaw - yaw)) == pytest.approx(1.0, abs=1e-3)  # yaw modulo 90 degrees
    assert boundary.center == pytest.approx([1.0, 2.0], abs=0.05)
    assert boundary.height == pytest.approx(2.6, abs=0.05)
    walls = walls_from_boundary(boundary, WallParams(thickness=0.1))
    assert len(walls) == 4
    inner = [np.linalg.norm(w.center[:2] - boundary.center) - w.half_size[1] for w in walls]
    assert sorted(inner) == pytest.approx([1.5, 1.5, 2.5, 2.5], abs=0.06)  # walls stand outside the floor
    assert fit_boundary(np.zeros((3, 3)), np.zeros((0, 3))) is None
