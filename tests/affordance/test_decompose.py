"""Convex decomposition: convex hulls that fill the solid, a cache that returns them again,
results independent of where the object stands, and workers that match the in-process run."""
from __future__ import annotations

import time

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull

from scenesit.affordance.decompose import decompose, decompose_many, hull_volume, volume_iou
from scenesit.affordance.repair import repair_mesh
from scenesit.conventions import yaw_rotation
from scenesit.errors import InputError
from scenesit.synth import make_chair


@pytest.fixture(scope="module")
def chair() -> trimesh.Trimesh:
    """A repaired procedural armchair (seat, arms, backrest, legs)."""
    return repair_mesh(make_chair("armchair", np.random.default_rng(3)).mesh)


@pytest.fixture(scope="module")
def chair_hulls(chair, tmp_path_factory) -> tuple[list[np.ndarray], object, float]:
    """(hulls, cache dir, seconds) of the chair decomposed once into a fresh cache."""
    cache = tmp_path_factory.mktemp("coacd")
    start = time.perf_counter()
    hulls = decompose(chair, cache_dir=cache)
    return hulls, cache, time.perf_counter() - start


def test_hulls_are_convex_and_in_the_world_frame(chair, chair_hulls):
    hulls, _, _ = chair_hulls
    assert 2 <= len(hulls) <= 12
    for h in hulls:
        assert h.dtype == np.float64 and h.ndim == 2 and h.shape[1] == 3
        hull = ConvexHull(h)
        assert hull.volume > 0
        # Every point is a vertex of its hull: a convex set, given by its corners.
        assert len(set(hull.vertices)) == len(h)
        assert np.all(h.min(axis=0) >= chair.bounds[0] - 0.02) and np.all(h.max(axis=0) <= chair.bounds[1] + 0.02)


def test_hulls_fill_the_repaired_mesh(chair, chair_hulls):
    hulls, _, _ = chair_hulls
    assert volume_iou(hulls, chair) >= 0.8


def test_cache_hit_is_fast_and_identical(chair, chair_hulls):
    hulls, cache, cold = chair_hulls
    start = time.perf_counter()
    again = decompose(chair, cache_dir=cache)
    warm = time.perf_counter() - start
    assert warm < 0.5 and warm < cold / 3
    assert len(again) == len(hulls) and all(np.array_equal(a, b) for a, b in zip(again, hulls))


def test_hulls_follow_a_moved_object(chair, chair_hulls, tmp_path):
    hulls, _, _ = chair_hulls
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = yaw_rotation(2.1), [1.7, -0.6, 0.0]
    moved = chair.copy().apply_transform(pose)
    moved_hulls = decompose(moved, cache_dir=tmp_path)  # a fresh cache: really decomposed again
    assert hull_volume(moved_hulls) == pytest.approx(hull_volume(hulls), rel=0.01)
    assert volume_iou(moved_hulls, moved) == pytest.approx(volume_iou(hulls, chair), abs=0.01)
    np.testing.assert_allclose(np.vstack(moved_hulls).min(axis=0), moved.bounds[0], atol=0.02)


def test_workers_match_the_in_process_run(chair, chair_hulls, tmp_path):
    hulls, _, _ = chair_hulls
    stool = repair_mesh(make_chair("stool_square", np.random.default_rng(4)).mesh)
    inline = decompose(stool, cache_dir=tmp_path / "inline")
    both = decompose_many([chair, stool], cache_dir=tmp_path / "workers", processes=2)
    for got, want in zip(both, (hulls, inline)):
        assert len(got) == len(want)
        assert hull_volume(got) == pytest.approx(hull_volume(want), rel=1e-6)


def test_convex_input_is_one_hull(tmp_path):
    box = trimesh.creation.box(extents=[0.5, 0.4, 0.3])
    (hull,) = decompose(box, cache_dir=tmp_path)
    assert ConvexHull(hull).volume == pytest.approx(0.06, rel=1e-6)


def test_open_mesh_is_refused(tmp_path):
    box = trimesh.creation.box(extents=[0.5, 0.4, 0.3])
    box.update_faces(np.arange(1, len(box.faces)))
    with pytest.raises(InputError, match="watertight"):
        decompose(box, cache_dir=tmp_path)
