"""Parametric furniture: watertight meshes, seats on their top surfaces, places, speed."""
import time

import numpy as np
import pytest

from scenesit.conventions import n_places
from scenesit.synth import (CHAIR_STYLES_HELDOUT, CHAIR_STYLES_TRAIN, PIECE_KINDS, make_chair,
                            make_piece)

ALL_STYLES = CHAIR_STYLES_TRAIN + CHAIR_STYLES_HELDOUT


def _check_seats_on_top(piece, cast_down):
    """Each seat centre lies on the mesh's top surface; forward is a horizontal unit vector."""
    centers = np.array([s.center for s in piece.seats])
    hit = cast_down([piece.mesh], centers[:, :2], centers[0, 2] + 0.05)
    np.testing.assert_allclose(hit, centers[:, 2], atol=0.01)
    for s in piece.seats:
        assert s.height == pytest.approx(s.center[2])
        assert s.forward[2] == 0.0 and np.linalg.norm(s.forward) == pytest.approx(1.0)


@pytest.mark.parametrize("style", ALL_STYLES)
def test_chair_styles_are_watertight_with_seat_on_top(style, cast_down):
    for seed in range(3):
        piece = make_chair(style, np.random.default_rng(seed))
        assert piece.mesh.is_watertight and piece.mesh.volume > 0
        assert piece.kind in ("chair", "stool", "bench") and piece.style == style
        assert 0.38 <= piece.seats[0].height <= 0.55
        assert np.allclose(piece.footprint.mean(axis=0), 0.0, atol=1e-9)
        _check_seats_on_top(piece, cast_down)


def test_backrest_is_behind_the_seat():
    """Forward is +X at the origin: the mesh rises above the seat only on the -X side."""
    for style in ("plain", "armchair", "high_back_slatted", "barrel"):
        piece = make_chair(style, np.random.default_rng(5))
        seat = piece.seats[0]
        v = piece.mesh.vertices
        high = v[v[:, 2] > seat.height + 0.2]  # backrest; armrests stay lower
        assert seat.has_backrest and len(high) > 0
        assert high[:, 0].max() < seat.center[0]


def test_seat_height_is_honoured_and_checked():
    piece = make_chair("plain", np.random.default_rng(0), seat_height=0.5)
    assert piece.seats[0].height == pytest.approx(0.5)
    assert piece.mesh.bounds[1, 2] > 0.5
    with pytest.raises(ValueError, match="seat_height"):
        make_chair("plain", np.random.default_rng(0), seat_height=1.2)
    with pytest.raises(ValueError, match="style"):
        make_chair("throne", np.random.default_rng(0))


def test_make_chair_is_seeded_and_fast():
    a = make_chair("armchair", np.random.default_rng(42))
    b = make_chair("armchair", np.random.default_rng(42))
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    make_chair("barrel", np.random.default_rng(0))  # warm up manifold3d
    start = time.perf_counter()
    for i, style in enumerate(ALL_STYLES * 3):
        make_chair(style, np.random.default_rng(i))
    per_chair = (time.perf_counter() - start) / (3 * len(ALL_STYLES))
    assert per_chair < 0.05


@pytest.mark.parametrize("kind", ["sofa", "bench"])
@pytest.mark.parametrize("places", [2, 3])
def test_sofas_and_benches_have_equal_places(kind, places, cast_down):
    piece = make_piece(kind, np.random.default_rng(places), places=places)
    widths = np.array([s.size[0] for s in piece.seats])
    assert len(piece.seats) == places == n_places(widths.sum())
    np.testing.assert_allclose(widths, widths[0])
    assert {s.object_id for s in piece.seats} == {piece.id} and {s.kind for s in piece.seats} == {kind}
    ys = np.sort([s.center[1] for s in piece.seats])
    np.testing.assert_allclose(np.diff(ys), widths[0])
    assert all(s.has_backrest == (kind == "sofa") for s in piece.seats)
    _check_seats_on_top(piece, cast_down)


def test_sofa_cushions_and_armrests(cast_down):
    piece = make_piece("sofa", np.random.default_rng(1), style="sofa_cushions", places=3)
    assert piece.style == "sofa_cushions" and piece.mesh.is_watertight
    s0 = piece.seats[0]
    # armrest beside the first place: 0.60-0.70 m top
    arm_y = s0.center[1] - s0.size[0] / 2 - 0.05
    arm = cast_down([piece.mesh], [[s0.center[0], arm_y]], 2.0)[0]
    assert 0.6 <= arm <= 0.7


def test_tables_and_shelves_have_no_seats():
    for seed in range(5):
        table = make_piece("table", np.random.default_rng(seed))
        assert table.kind == "table" and table.seats == []
        assert 0.70 <= table.mesh.bounds[1, 2] <= 0.78
        shelf = make_piece("shelf", np.random.default_rng(seed))
        assert shelf.kind == "shelf" and shelf.seats == [] and shelf.mesh.bounds[1, 2] >= 1.2
    with pytest.raises(ValueError, match="kind"):
        make_piece("bed", np.random.default_rng(0))
    assert set(PIECE_KINDS) >= {"chair", "stool", "sofa", "bench", "table", "shelf"}


def test_moved_carries_seats_with_the_mesh(cast_down):
    piece = make_chair("plain", np.random.default_rng(3))
    moved = piece.moved((1.0, -2.0), np.pi / 2, piece_id=7)
    seat = moved.seats[0]
    assert moved.id == 7 and seat.object_id == 7
    np.testing.assert_allclose(seat.forward, [0.0, 1.0, 0.0], atol=1e-12)
    _check_seats_on_top(moved, cast_down)
    np.testing.assert_allclose(piece.seats[0].forward, [1.0, 0.0, 0.0])  # original untouched


@pytest.mark.parametrize("style", [s for s in CHAIR_STYLES_TRAIN + CHAIR_STYLES_HELDOUT if "stool" not in s])
def test_every_seat_is_wide_enough_for_a_pelvis(style):
    # The humanoid's pelvis is 0.36 m wide; a seat between armrests or a tub's wall must leave it room.
    widths = [make_chair(style, np.random.default_rng(seed)).seats[0].size[0] for seed in range(20)]
    assert min(widths) >= 0.40, f"{style}: narrowest seat {min(widths):.3f} m"
