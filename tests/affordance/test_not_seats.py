"""What looks like a seat but is none, and a seat whose back is an object of its own (easy synth rooms).

Each room here gave a false seat before the rule it tests: a shelf's board roofed by its next board
(``surfaces._roofed``), a sparsely scanned table's fragments level with its top read as bar stools
(``seats._part_of_a_top``), a barrel chair's round back segmented apart from its seat read as a high
stool beside a low one (``seats._split_back``).
"""
from __future__ import annotations

import numpy as np

from scenesit.affordance import detect, match_seats, object_labels


def _detect(seed, synth_room, make_world):
    room, scan = synth_room(seed)
    detection = detect(make_world(scan.points))
    labels = object_labels({s.id: s.point_indices for s in detection.segments}, scan.labels)
    return room, detection, labels


def _seats_on(piece_id, detection, labels):
    return [s for s in detection.seats if labels.get(s.object_id) == piece_id]


def test_shelf_board_roofed_by_the_next_board_is_no_seat(synth_room, make_world):
    room, detection, labels = _detect(2035, synth_room, make_world)
    shelf = next(p for p in room.pieces if p.kind == "shelf" and np.allclose(p.mesh.bounds[1, 2], 1.56, atol=0.02))
    assert not _seats_on(shelf.id, detection, labels), [(s.kind, s.center.round(2)) for s in detection.seats]
    result = match_seats(detection.seats, room.seats, labels)
    assert result.n_matched == result.n_true == len(detection.seats)


def test_table_fragments_level_with_its_top_are_no_bar_stools(synth_room, make_world):
    room, detection, labels = _detect(1017, synth_room, make_world)
    tables = [p.id for p in room.pieces if p.kind == "table"]
    assert not [s for t in tables for s in _seats_on(t, detection, labels)]
    assert not [s for s in detection.seats if s.height > 0.6], [(s.kind, s.center.round(2)) for s in detection.seats]
    assert match_seats(detection.seats, room.seats, labels).n_matched == len(room.seats)


def test_barrel_chair_with_its_back_split_off_faces_away_from_it(synth_room, make_world):
    room, detection, labels = _detect(2027, synth_room, make_world)
    chair = next(p for p in room.pieces if p.kind == "chair" and p.style == "barrel")
    seats = _seats_on(chair.id, detection, labels)
    assert len(seats) == 1, [(s.kind, s.center.round(2)) for s in seats]
    assert seats[0].kind == "chair" and seats[0].has_backrest
    assert float(seats[0].forward @ chair.seats[0].forward) > np.cos(np.radians(20))
    assert np.linalg.norm(seats[0].center - chair.seats[0].center) < 0.1
