"""Geom tessellation: closed, outward-wound, the right size; mesh colours in MuJoCo's frame."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh

from scenesit.render import geometry


def _volume(pos: np.ndarray, faces: np.ndarray) -> float:
    """Signed volume (divergence theorem): positive when faces wind outward."""
    a, b, c = (pos[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


P = geometry.TessellationParams(slices=48, stacks=24)


@pytest.mark.parametrize("mesh, volume", [
    (geometry.sphere(0.5, P), 4 / 3 * np.pi * 0.125),
    (geometry.capsule(0.2, 0.5, P), np.pi * 0.04 * 1.0 + 4 / 3 * np.pi * 0.008),
    (geometry.cylinder(0.3, 0.4, P), np.pi * 0.09 * 0.8),
    (geometry.box([0.1, 0.2, 0.3]), 0.2 * 0.4 * 0.6),
])
def test_primitives_closed_outward_and_sized(mesh, volume):
    pos, nrm, faces = mesh
    assert _volume(pos, faces) == pytest.approx(volume, rel=0.01)
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0)
    assert np.all(np.einsum("ij,ij->i", nrm, pos) >= -1e-9)  # normals point away from the centre


def test_colored_mesh_lands_where_mujoco_puts_it(tmp_path):
    """An OBJ with vertex colours, offset and rotated: MuJoCo recentres it; we match MuJoCo."""
    box = trimesh.creation.box(extents=[1.0, 2.0, 0.5])
    box.apply_transform(trimesh.transformations.rotation_matrix(0.4, [0, 0, 1]))
    box.apply_translation([3.0, 1.0, 0.25])
    box.visual.vertex_colors = np.tile([200, 20, 10, 255], (len(box.vertices), 1))
    (tmp_path / "meshes").mkdir()
    box.export(tmp_path / "meshes" / "room_visual.obj")
    xml = """<mujoco><compiler meshdir="meshes"/>
      <asset><mesh name="room_visual" file="room_visual.obj" scale="1.5 1.5 1.5"/></asset>
      <worldbody><geom name="room_visual" type="mesh" mesh="room_visual" pos="0.5 0 0" euler="0 0 0.3"/></worldbody>
    </mujoco>"""
    path = tmp_path / "scene.xml"
    path.write_text(xml)
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    files = geometry.mesh_files(path)
    assert files == {0: tmp_path / "meshes" / "room_visual.obj"}
    ours = geometry.geom_mesh(model, 0, files)
    assert np.allclose(ours.colors, np.array([200, 20, 10]) / 255, atol=1e-6)
    rot = data.geom_xmat[0].reshape(3, 3)
    ours_world = ours.transformed(rot, data.geom_xpos[0]).positions
    mj = model.mesh_vert @ rot.T + data.geom_xpos[0]
    # Same vertex set (MuJoCo may reorder): each of ours is on one of MuJoCo's.
    d = np.linalg.norm(ours_world[:, None] - mj[None], axis=2).min(axis=1)
    assert d.max() < 1e-5


def test_uncoloured_mesh_uses_mujoco_vertices_flat_shaded():
    xml = """<mujoco><asset><mesh name="m" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/></asset>
      <worldbody><geom type="mesh" mesh="m" rgba="0 1 0 1"/></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    mesh = geometry.geom_mesh(model, 0, {})
    assert len(mesh.faces) == 4 and len(mesh.positions) == 12
    assert np.allclose(mesh.colors, [0, 1, 0])
    assert _volume(mesh.positions, mesh.faces) == pytest.approx(1 / 6, rel=1e-4)


def test_crease_shading_keeps_edges_sharp_and_curves_smooth():
    cube = trimesh.creation.box(extents=[1, 1, 1])
    v, n, c, f = geometry.crease_shaded(cube.vertices, cube.faces, np.ones((8, 3)))
    assert len(v) == 24 and len(np.unique(n.round(3), axis=0)) == 6  # one normal per side
    assert np.allclose(v[f], cube.vertices[cube.faces])
    ball = trimesh.creation.icosphere(2)
    v, n, c, f = geometry.crease_shaded(ball.vertices, ball.faces, np.ones((len(ball.vertices), 3)))
    assert len(v) == len(ball.vertices)  # nothing split on a smooth surface
    radial = v / np.linalg.norm(v, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", n, radial).min() > 0.99
