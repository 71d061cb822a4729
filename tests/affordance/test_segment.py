"""Segmentation of synth room scans into floor, walls and furniture instances."""
from __future__ import annotations

import numpy as np
import pytest

from scenesit.affordance import SegmentParams, segment_objects

_SEEDS = (710, 711)  # rooms no other test module uses


@pytest.mark.parametrize("seed", _SEEDS)
def test_each_piece_is_one_instance(seed, synth_room, make_world):
    room, scan = synth_room(seed)
    segments, floor_idx, wall_idx = segment_objects(make_world(scan.points))
    owner = np.full(len(scan.points), -1)
    for seg in segments:
        owner[seg.point_indices] = seg.id
    for piece in room.pieces:
        mine = scan.labels == piece.id
        if mine.sum() < 300:  # barely seen: nothing to hold it to
            continue
        ids, counts = np.unique(owner[mine], return_counts=True)
        main = ids[np.argmax(counts)]
        assert main >= 0, f"piece {piece.id} ({piece.kind}) lost in structure"
        assert counts.max() / mine.sum() >= 0.8, f"piece {piece.id} ({piece.kind}) split"
        held = scan.labels[owner == main]
        assert np.mean(held == piece.id) >= 0.9, f"piece {piece.id} ({piece.kind}) merged with others"


@pytest.mark.parametrize("seed", _SEEDS)
def test_floor_and_walls_are_structure(seed, synth_room, make_world):
    _, scan = synth_room(seed)
    segments, floor_idx, wall_idx = segment_objects(make_world(scan.points))
    structure = scan.labels == -1
    assert np.mean(structure[floor_idx]) > 0.97
    assert np.mean(structure[wall_idx]) > 0.97
    assert (len(floor_idx) + len(wall_idx)) / structure.sum() > 0.9
    assert len(np.intersect1d(floor_idx, wall_idx)) == 0


def test_segments_are_disjoint_bounded_and_reproducible(synth_room, make_world):
    _, scan = synth_room(_SEEDS[0])
    world = make_world(scan.points)
    first, _, _ = segment_objects(world)
    again, _, _ = segment_objects(world)
    assert [s.point_indices.tolist() for s in first] == [s.point_indices.tolist() for s in again]
    all_idx = np.concatenate([s.point_indices for s in first])
    assert len(all_idx) == len(np.unique(all_idx))
    for seg in first:
        pts = scan.points[seg.point_indices]
        assert seg.point_indices.dtype == np.int64
        assert np.all(pts >= seg.bbox_min - 1e-9) and np.all(pts <= seg.bbox_max + 1e-9)
        assert seg.kind in ("chair", "stool", "sofa", "bench", "table", "shelf", "other")


def test_sofa_against_a_wall_keeps_its_back(make_world, rng):
    """A sofa 3 cm from a wall: the wall goes, the sofa stays whole."""
    import trimesh

    from scenesit.synth import make_piece

    sofa = make_piece("sofa", rng, places=3)
    depth = sofa.mesh.bounds[1, 0] - sofa.mesh.bounds[0, 0]
    sofa = sofa.moved((-2.0 + depth / 2 + 0.03, 0.0), 0.0)
    on_sofa, _ = trimesh.sample.sample_surface(sofa.mesh, 30_000, seed=1)
    wall = np.column_stack([np.full(40_000, -2.0), rng.uniform(-2, 2, 40_000), rng.uniform(0, 2.5, 40_000)])
    floor = np.column_stack([rng.uniform(-2, 2, (40_000, 2)), np.zeros(40_000)])
    pts = np.vstack([on_sofa, wall, floor]) + rng.normal(0.0, 0.004, (110_000, 3))
    segments, floor_idx, wall_idx = segment_objects(make_world(pts))
    assert np.count_nonzero(wall_idx < 30_000) < 150, "(almost) no sofa point is taken for the wall"
    assert len(wall_idx) > 0.9 * 40_000
    sofa_seg = max(segments, key=lambda s: np.count_nonzero(s.point_indices < 30_000))
    assert sofa_seg.kind == "sofa"
    assert np.count_nonzero(sofa_seg.point_indices < 30_000) > 0.95 * np.count_nonzero(on_sofa[:, 2] > 0.05)


def test_shelf_whose_upper_part_floats_stays_one_instance(make_world, rng):
    """Side panels unseen between 0.75 and 0.85 m: the upper boards (up to 1.45 m) join the lower part."""

    def box_points(lo, hi, n):
        return rng.uniform(lo, hi, (n, 3))

    lower = np.vstack([box_points((0.0, -0.45, 0.0), (0.35, -0.43, 0.75), 3000),
                       box_points((0.0, 0.43, 0.0), (0.35, 0.45, 0.75), 3000),
                       box_points((0.0, -0.43, 0.43), (0.35, 0.43, 0.45), 6000)])
    upper = np.vstack([box_points((0.0, -0.45, 0.85), (0.35, -0.43, 1.45), 3000),
                       box_points((0.0, 0.43, 0.85), (0.35, 0.45, 1.45), 3000),
                       box_points((0.0, -0.43, 0.85), (0.35, 0.43, 0.87), 6000),
                       box_points((0.0, -0.43, 1.23), (0.35, 0.43, 1.25), 6000)])
    floor = np.column_stack([rng.uniform(-2, 2, (40_000, 2)), np.zeros(40_000)])
    pts = np.vstack([lower, upper, floor]) + rng.normal(0.0, 0.003, (len(lower) + len(upper) + 40_000, 3))
    segments, _, _ = segment_objects(make_world(pts))
    n_shelf = len(lower) + len(upper)
    shelf = max(segments, key=lambda s: np.count_nonzero(s.point_indices < n_shelf))
    assert np.count_nonzero(shelf.point_indices < len(lower)) > 0.9 * len(lower)
    held_upper = np.count_nonzero((shelf.point_indices >= len(lower)) & (shelf.point_indices < n_shelf))
    assert held_upper > 0.9 * len(upper)


def test_first_point_per_voxel_matches_unique_rows():
    from scenesit.affordance.segment import _first_per_voxel

    pts = np.random.default_rng(0).uniform(-3.0, 3.0, (20_000, 3))
    _, reference = np.unique(np.floor(pts / 0.05).astype(np.int64), axis=0, return_index=True)
    assert np.array_equal(_first_per_voxel(pts, 0.05), reference)


def test_sparsely_seen_piece_is_an_instance_of_its_own(make_world, rng):
    """A chair seen by 180 points (8 cm apart, far from the scan path) beside a densely seen
    room: its points fall apart on the fine grid, the coarse grid keeps them one instance."""
    import trimesh

    from scenesit.synth import make_chair

    chair = make_chair("plain", np.random.default_rng(7))
    sparse, _ = trimesh.sample.sample_surface(chair.mesh, 180, seed=2)
    dense = np.column_stack([rng.uniform(1.0, 1.6, 20_000), rng.uniform(-0.3, 0.3, 20_000),
                             rng.uniform(0.0, 0.7, 20_000)])  # a densely seen cabinet, 1 m away
    floor = np.column_stack([rng.uniform(-2, 2, (60_000, 2)), np.zeros(60_000)])
    pts = np.vstack([sparse, dense, floor]) + rng.normal(0.0, 0.002, (len(sparse) + 80_000, 3))
    segments, _, _ = segment_objects(make_world(pts))
    held = max(np.count_nonzero(s.point_indices < len(sparse)) for s in segments)
    assert held > 0.8 * np.count_nonzero(sparse[:, 2] > 0.05)


def test_sparse_wall_remnant_is_not_furniture(rng):
    """A coarse-grid cluster must reach the floor and have depth: a 4 cm slab along a wall starting
    15 cm up (what the structure removal left in a generated room, seed 3000, walling off a corridor)
    is not furniture, nor is a shelf board on a wall; a sparse box standing on the floor is."""
    from scenesit.affordance.segment import SegmentParams, _like_furniture
    p = SegmentParams()
    slab = np.column_stack([rng.uniform(2.74, 2.78, 400), rng.uniform(-2.5, 1.3, 400), rng.uniform(0.15, 1.75, 400)])
    low_slab = slab - [0.0, 0.0, 0.15]                      # reaching the floor, but 4 cm deep
    board = np.column_stack([rng.uniform(0.0, 0.8, 200), rng.uniform(0.0, 0.3, 200), rng.uniform(1.2, 1.25, 200)])
    box = np.column_stack([rng.uniform(-1.5, -1.0, 300), rng.uniform(-0.3, 0.3, 300), rng.uniform(0.0, 0.5, 300)])
    assert not _like_furniture(slab, p) and not _like_furniture(low_slab, p) and not _like_furniture(board, p)
    assert _like_furniture(box, p)


def test_wall_patch_refit_keeps_to_one_face_of_a_thin_wall(rng):
    """An interior wall 0.1 m thick, one face seen along y 0-3 m, the other along y -3 to -1.5 m: the
    voted plane between them is refitted onto the face seen more, square to it (a line fitted through
    both faces runs slanted across the wall and removes neither whole)."""
    from scenesit.affordance.segment import SegmentParams, _refit_face

    a = np.column_stack([np.zeros(600), rng.uniform(0.0, 3.0, 600)])
    b = np.column_stack([np.full(300, 0.1), rng.uniform(-3.0, -1.5, 300)])
    xy = np.vstack([a, b]) + rng.normal(0.0, 0.003, (900, 2))
    theta = np.mod(rng.normal(0.0, 0.02, 900), np.pi)  # normals along x, sign free
    normal, offset, inliers = _refit_face(xy, theta, np.array([1.0, 0.0, 0.0]), -0.05, np.radians(20.0),
                                          SegmentParams())
    assert abs(normal[1]) < 0.01 and abs(normal[0]) > 0.999
    assert abs(offset) < 0.005  # on the face x = 0
    assert np.all(inliers < 600) and len(inliers) >= 590
