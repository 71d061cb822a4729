"""Virtual scanner: counts, noise, labels, occlusion, colour, speed; sensor frames."""
import time

import numpy as np
import pytest

from scenesit.conventions import apply_transform
from scenesit.synth import generate_room, perturb_frame, scan_room


def _distances(o3d_scene, meshes, points):
    import open3d as o3d

    return o3d_scene(meshes).compute_distance(o3d.core.Tensor(points.astype(np.float32))).numpy()


def test_counts_labels_and_bounds(room, scan):
    assert scan.points.shape == (200_000, 3) and scan.points.dtype == np.float64
    assert scan.labels.shape == (200_000,) and scan.colors.shape == (200_000, 3)
    assert scan.colors.dtype == np.uint8
    assert set(np.unique(scan.labels)) <= {-1} | {p.id for p in room.pieces}
    counts = np.bincount(scan.labels + 1)
    assert counts[0] > 0.5 * len(scan.points)  # walls and floor dominate a room scan
    assert np.all(counts[1:] > 50)  # and every piece is seen
    assert np.all(np.abs(scan.points[:, :2]) < room.size / 2 + 0.15)
    assert scan.points[:, 2].min() > -0.1 and scan.points[:, 2].max() < room.wall_height + 0.1
    v = scan.viewpoints
    assert 3 <= len(v) <= 6 and np.all((v[:, 2] >= 1.2) & (v[:, 2] <= 1.7))


def test_labels_name_the_surface_each_point_lies_on(room, scan, o3d_scene):
    """The nearest surface of a point is the one of its label (nearly always: noise blurs contacts)."""
    meshes = [room.structure] + [p.mesh for p in room.pieces]
    dist = np.stack([_distances(o3d_scene, [m], scan.points[::20]) for m in meshes], axis=1)
    nearest = np.argmin(dist, axis=1) - 1  # -1 for the structure, piece id otherwise
    assert np.mean(nearest == scan.labels[::20]) > 0.99


def test_noise_level(room, o3d_scene):
    meshes = [room.structure] + [p.mesh for p in room.pieces]
    clean = scan_room(room, np.random.default_rng(1), n_points=20_000, noise_m=0.0, noise_per_m=0.0)
    assert np.median(_distances(o3d_scene, meshes, clean.points)) < 1e-4
    noisy = scan_room(room, np.random.default_rng(1), n_points=20_000, noise_m=0.01, noise_per_m=0.0)
    med = np.median(_distances(o3d_scene, meshes, noisy.points))
    # range noise along the ray, sigma 1 cm: median |n| = 6.7 mm times the incidence cosine
    assert 0.003 < med < 0.0068
    default = scan_room(room, np.random.default_rng(1), n_points=20_000)
    assert 0.002 < np.median(_distances(o3d_scene, meshes, default.points)) < 0.01


def test_occlusion_first_hit_only(room, o3d_scene):
    """Every point (noise off) is the first surface on its ray from some viewpoint; none lie inside furniture."""
    import open3d as o3d

    scan = scan_room(room, np.random.default_rng(2), n_points=20_000, noise_m=0.0, noise_per_m=0.0)
    scene = o3d_scene([room.structure] + [p.mesh for p in room.pieces])
    pts = scan.points[::10]
    visible = np.zeros(len(pts), dtype=bool)
    for view in scan.viewpoints:
        d = pts - view
        r = np.linalg.norm(d, axis=1)
        rays = np.hstack([np.tile(view, (len(pts), 1)), d / r[:, None]]).astype(np.float32)
        t = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
        visible |= np.abs(t - r) < 2e-3
    assert visible.all()
    noisy = scan_room(room, np.random.default_rng(2), n_points=50_000)
    furniture = o3d_scene([p.mesh for p in room.pieces])
    sd = furniture.compute_signed_distance(o3d.core.Tensor(noisy.points.astype(np.float32))).numpy()
    assert np.sum(sd < -0.03) == 0


def test_colour_dropout_and_views(room):
    scan = scan_room(room, np.random.default_rng(3), n_points=10_000, colour=False, dropout=0.5, n_views=2)
    assert scan.colors is None and len(scan.points) == 10_000 and len(scan.viewpoints) == 2
    coloured = scan_room(room, np.random.default_rng(3), n_points=10_000)
    for p in room.pieces[:3]:
        mean = coloured.colors[coloured.labels == p.id].astype(float).mean(axis=0)
        assert np.all(np.abs(mean - 0.85 * p.color.astype(float)) < 0.2 * 255)
    with pytest.raises(ValueError, match="n_points"):
        scan_room(room, np.random.default_rng(0), n_points=10)
    with pytest.raises(ValueError, match="dropout"):
        scan_room(room, np.random.default_rng(0), dropout=1.0)


def test_scan_is_seeded_and_fast(room):
    a = scan_room(room, np.random.default_rng(4), n_points=5_000)
    b = scan_room(room, np.random.default_rng(4), n_points=5_000)
    np.testing.assert_array_equal(a.points, b.points)
    big = generate_room(5)
    start = time.perf_counter()
    scan_room(big, np.random.default_rng(0), n_points=300_000)
    assert time.perf_counter() - start < 5.0


@pytest.mark.parametrize("up", ["z", "y"])
@pytest.mark.parametrize("units", ["m", "cm", "mm"])
def test_perturb_frame_round_trip(up, units, scan):
    pts = scan.points[:1000]
    inp, input_to_world = perturb_frame(pts, np.random.default_rng(5), up=up, units=units, tilt_deg=4.0,
                                        yaw_deg=None)
    scale = {"m": 1.0, "cm": 100.0, "mm": 1000.0}[units]
    np.testing.assert_allclose(apply_transform(inp, input_to_world), pts, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(inp[1] - inp[0]), scale * np.linalg.norm(pts[1] - pts[0]))
    up_in_input = np.linalg.solve(input_to_world[:3, :3], [0.0, 0.0, 1.0])
    up_in_input /= np.linalg.norm(up_in_input)
    axis = [0.0, 1.0, 0.0] if up == "y" else [0.0, 0.0, 1.0]
    angle = np.degrees(np.arccos(np.clip(np.dot(up_in_input, axis), -1, 1)))
    assert angle == pytest.approx(4.0, abs=1e-6)
    level, level_to_world = perturb_frame(pts, np.random.default_rng(5), up=up, units=units)
    np.testing.assert_allclose(level_to_world[:3, :3] * scale,
                               np.eye(3) if up == "z" else [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-12)
    with pytest.raises(ValueError, match="up"):
        perturb_frame(pts, np.random.default_rng(0), up="x")


@pytest.mark.parametrize("seed", range(6))
def test_a_viewpoint_stands_in_front_of_each_seating_object(seed):
    # A person scanning a room walks around the furniture: every seat top is seen from its front.
    room = generate_room(seed)
    views = scan_room(room, np.random.default_rng(seed), n_points=5_000).viewpoints
    seating = [p for p in room.pieces if p.seats]
    assert 3 <= len(views) <= 6
    for piece in seating[:len(views)]:
        center = np.mean([s.center[:2] for s in piece.seats], axis=0)
        forward = np.mean([s.forward[:2] for s in piece.seats], axis=0)
        ahead = (views[:, :2] - center) @ (forward / np.linalg.norm(forward))
        near = np.linalg.norm(views[:, :2] - center, axis=1) <= 2.0
        assert np.any(near & (ahead > 0.5)), f"piece {piece.id} ({piece.kind}) has no viewpoint in front"
