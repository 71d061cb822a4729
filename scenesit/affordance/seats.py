"""Seat detection: from a scan (or mesh) to the places where a person can sit.

``detect`` segments the furniture (``segment.py``), finds each object's seat regions
(``surfaces.py``), and turns each region into one ``Seat`` per place: chairs and stools
one, sofas and benches ``n_places(width)`` equal places along their width. A seat faces
away from its backrest; a stool at a counter or table (a bar stool: a higher top beside it or
over it; a low stool: a top over it, a chair tucked under a table whose back went unseen) faces that top, another
stool the center of the room's floor rectangle; a backless bench faces the side of its long
axis toward the table it stands at, else the side that points more toward the room's centre.
An object that is only a chair's back at a table's edge gives a guessed chair (``hidden.py``).
A top standing by the arm of a lower seat with a backrest (at most 0.3 m higher) is that seat's side
table, not a stool, whichever object its top went to.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from scenesit.affordance.hidden import HiddenSeatParams, backs_over_a_top, seat_behind_back
from scenesit.affordance.segment import ObjectSegment, SegmentParams, segment_and_analyze
from scenesit.affordance.surfaces import SeatRegion, _rectangle, lower_seats_beside
from scenesit.conventions import apply_transform
from scenesit.errors import InputError
from scenesit.schema import SceneObject, Seat, SeatsDocument


_HIGH_SEAT = 0.6  # metres: a stool this high (a bar stool) faces a top within _TOP_REACH; a lower one only
_TUCKED_REACH = 0.1  # ... when its centre is at most this far outside the top (metres): tucked under it
_TOP_MIN_AREA = 0.15  # a backless seat faces a counter or table top (at least this large, square metres) ...
_TOP_RISE = (0.15, 0.55)  # ... this much higher than the seat (metres) ...
_TOP_REACH = (0.35, 0.35)  # ... the seat's centre at most this far outside / inside its edge
_UNDER_SEAT = (0.1, 0.8)  # metres: a seat this far under another seat's surface is none
_SIDE_TABLE_RISE = 0.3  # metres: a backless top this much higher than a seat with a back beside it is a side table
_BACK_DEPTH = 0.25  # metres: ... standing by its arm, at most this far behind its seat (a backrest's depth) ...
_BACK_TOWARD = np.cos(np.radians(45.0))  # ... or its backrest this close to the direction toward that seat
_GUESS_TAKEN = 0.3  # metres: a seat guessed from a back alone this close to a found seat is that seat
_SAME_PLACE = 0.15  # metres: two regions' centres this close at one height are one place
_SPLIT_BACK = (0.2, 0.5, 0.45)  # metres: a high backless "seat" this much higher than a low backless one, within
# the last of it (its rim beside, not over it), is that seat's back, split off its object
_TOP_LEVEL = (0.03, 0.1)  # metres: a high backless seat this close in height to a top and this near it is part of it


@dataclass(frozen=True)
class SeatParams:
    """Seat detection settings."""

    mesh_samples: int = 200_000  # points sampled on a mesh's surface (area-weighted)
    mesh_seed: int = 0  # seed of that sampling, so results are reproducible
    segment: SegmentParams = field(default_factory=SegmentParams)


@dataclass
class Detection:
    """Everything ``detect`` found in one scan.

    Attributes:
        seats: one per place, ids 0..k-1.
        objects: every furniture instance (the seats' ``object_id`` refers to them).
        segments: the instances' points (same ids as ``objects``).
        floor_idx: (k,) int64, indices of floor points in ``world.points``.
        wall_idx: (k,) int64, indices of walls, ceiling and other structure.
        world: the scan that was segmented (for a mesh input: its surface samples).
    """

    seats: list[Seat]
    objects: list[SceneObject]
    segments: list[ObjectSegment]
    floor_idx: np.ndarray
    wall_idx: np.ndarray
    world: object


def detect(world, params: SeatParams = SeatParams()) -> Detection:
    """Segment a world-frame scan and detect its seats.

    Args:
        world: a ``WorldScan``: ``points`` (n, 3) float64, world frame (metres, +Z up, floor
            z = 0), ``normals`` (n, 3) or None, ``faces`` (m, 3) int or None (a mesh: its
            surface is sampled first), ``input_to_world`` (4, 4) affine.
        params: settings.

    Returns:
        The detection; ``seats`` is empty when the room has none.

    Raises:
        InputError: the scan has no points.
    """
    world = _as_point_scan(world, params)
    if len(world.points) == 0:
        raise InputError("the scan has no points")
    seg = segment_and_analyze(world, params.segment)
    points = np.asarray(world.points, dtype=np.float64)
    room_xy = _room_center(points, seg.floor_idx, seg.wall_idx)
    to_input = np.linalg.inv(np.asarray(world.input_to_world, dtype=np.float64))
    tops = [t for analysis in seg.analyses for t in analysis.surfaces if t.area * t.fill >= _TOP_MIN_AREA]
    seats: list[Seat] = []
    regions = [r for analysis in seg.analyses for r in analysis.seats]
    backs = {id(r): _split_back(r, regions) for r in regions}
    split_backs = {id(b) for b in backs.values() if b is not None}
    for segment, analysis in zip(seg.segments, seg.analyses):
        for region in analysis.seats:
            if _under_a_seat(region, regions) or _seen_better(region, regions) or _side_table(region, regions) \
                    or _part_of_a_top(region, tops) or id(region) in split_backs:
                continue
            facing, kind, back = None, region.kind, backs[id(region)]
            if back is not None:  # the seat of a chair whose back is an object of its own: it faces away from it
                facing, kind = region.center[:2] - back.center[:2], "chair"
            elif region.kind == "bench" or (region.kind == "stool" and region.center[2] > _HIGH_SEAT):
                facing = _facing_top(region, tops)
            elif region.center[2] > _HIGH_SEAT and region.places == 1:
                # a bar stool with a low back faces the counter's edge, square to it: a back seen over a
                # seat's strip gives its direction only roughly
                facing = _facing_top(region, tops)
                if facing is not None and facing @ -region.backrest_dir < _BACK_TOWARD:
                    facing = None
            elif region.kind == "stool":  # a low stool faces a table only tucked under it (a chair whose back went unseen)
                facing = _facing_top(region, tops, reach_out=_TUCKED_REACH)
            for center, forward, size in _places(region, room_xy, facing):
                seats.append(Seat(id=len(seats), object_id=segment.id, kind=kind, center=center,
                                  forward=forward, size=size, height=float(center[2]),
                                  has_backrest=region.backrest_dir is not None or back is not None,
                                  confidence=region.confidence,
                                  center_input=apply_transform(center, to_input)[0]))
    split_off: list[ObjectSegment] = []
    for i, (segment, analysis) in enumerate(zip(seg.segments, seg.analyses)):
        own = points[segment.point_indices]
        if segment.kind == "other" and not analysis.seats:
            backs = [np.ones(len(own), dtype=bool)]
        elif segment.kind == "table":  # backs that touch the table fell into its object
            backs = [b for t in analysis.surfaces if t.area * t.fill >= _TOP_MIN_AREA for b in backs_over_a_top(own, t)]
        else:
            continue
        taken = np.zeros(len(own), dtype=bool)
        for back in backs:
            guess = seat_behind_back(own[back], tops)
            if guess is not None and any(np.linalg.norm(s.center[:2] - guess[0][:2]) < _GUESS_TAKEN for s in seats):
                guess = None  # the back of a chair whose seat was found, split off its object
            if guess is None:
                continue
            center, forward = guess  # a chair pushed under a table, only its back seen
            if segment.kind == "other":
                segment.kind, object_id = "chair", segment.id
            else:  # the back becomes an object of its own, off the table's
                object_id = len(seg.segments) + len(split_off)
                split_off.append(ObjectSegment.of_points(object_id, "chair", segment.point_indices[back], points))
                taken |= back
            seats.append(Seat(id=len(seats), object_id=object_id, kind="chair", center=center, forward=forward,
                              size=np.array([0.45, 0.42]), height=float(center[2]), has_backrest=True,
                              confidence=HiddenSeatParams().confidence,
                              center_input=apply_transform(center, to_input)[0]))
        if taken.any():
            seg.segments[i] = ObjectSegment.of_points(segment.id, segment.kind, segment.point_indices[~taken], points)
    seg.segments.extend(split_off)
    objects = [SceneObject(id=s.id, kind=s.kind, bbox_min=s.bbox_min, bbox_max=s.bbox_max,
                           points=len(s.point_indices)) for s in seg.segments]
    return Detection(seats=seats, objects=objects, segments=seg.segments, floor_idx=seg.floor_idx,
                     wall_idx=seg.wall_idx, world=world)


def detect_seats(scan_or_mesh, *, up: str | None = None, units: str | None = None) -> list[Seat]:
    """Every place a person can sit in a scan or mesh.

    Args:
        scan_or_mesh: a file path (any format ``scenesit.reconstruct.prepare`` reads) or a
            ``WorldScan`` already in the world frame.
        up: the input's up axis (e.g. "y", "+z"), None to detect it (files only).
        units: the input's length unit (m, cm, mm), None to detect it (files only).

    Returns:
        The seats (world frame, ``center_input`` in the input's frame); [] when none.
    """
    if isinstance(scan_or_mesh, (str, os.PathLike)):
        from scenesit.reconstruct import prepare

        world = prepare(scan_or_mesh, up=up, units=units)
    else:
        world = scan_or_mesh
    return detect(world).seats


def seats_document(detection: Detection, input_name: str) -> SeatsDocument:
    """The seats JSON document of a detection.

    Args:
        detection: from ``detect``.
        input_name: the input file name, as given by the user.
    """
    return SeatsDocument(input=str(input_name),
                         input_to_world=np.asarray(detection.world.input_to_world, dtype=np.float64),
                         seats=list(detection.seats), objects=list(detection.objects))


def _as_point_scan(world, params: SeatParams):
    """The scan itself, or for a mesh its area-weighted surface samples with face normals."""
    faces = getattr(world, "faces", None)
    if faces is None or len(faces) == 0:
        return world
    import trimesh

    mesh = trimesh.Trimesh(vertices=np.asarray(world.points, dtype=np.float64),
                           faces=np.asarray(faces, dtype=np.int64), process=False)
    if mesh.area <= 0:
        raise InputError("the mesh has no surface area (all faces are degenerate)")
    points, face_idx = trimesh.sample.sample_surface(mesh, params.mesh_samples, seed=params.mesh_seed)
    return dataclasses.replace(world, points=np.asarray(points, dtype=np.float64),
                               normals=np.asarray(mesh.face_normals[face_idx], dtype=np.float64),
                               colors=None, faces=None)


def _room_center(points: np.ndarray, floor_idx: np.ndarray, wall_idx: np.ndarray) -> np.ndarray:
    """(2,) world xy of the center of the floor rectangle, from the floor and wall points.

    The rectangle is the minimum-area rectangle of their footprint (so a room turned about
    +Z still gets its own rectangle); without floor or walls, the bounding box of all points.
    """
    idx = np.concatenate([floor_idx, wall_idx])
    xy = points[idx, :2] if len(idx) >= 10 else points[:, :2]
    try:
        hull = xy[ConvexHull(xy).vertices]
    except (QhullError, ValueError):
        return 0.5 * (xy.min(axis=0) + xy.max(axis=0))
    center, _, _ = _rectangle(hull)
    return center


def _under_a_seat(region: SeatRegion, regions: list[SeatRegion]) -> bool:
    """Whether another seat region covers this one's centre from ``_UNDER_SEAT`` above (a footrest
    under a bar stool's seat, seen as an object of its own): nobody sits there."""
    c = region.center
    for o in regions:
        if o is region or not _UNDER_SEAT[0] < o.center[2] - c[2] < _UNDER_SEAT[1]:
            continue
        if np.all(np.abs(o.surface.local(c[None, :2])[0]) <= o.surface.half):
            return True
    return False


def _side_table(region: SeatRegion, regions: list[SeatRegion]) -> bool:
    """Whether a top stands by the arm of a lower seat with a backrest, at most ``_SIDE_TABLE_RISE`` above
    it (``surfaces.lower_seats_beside``): beyond that seat's end along its width, not behind its back;
    backless, or with its "backrest" toward that seat (the arm read as one). That is a side table by a
    sofa's arm, split from it or joined to the arm's object rather than the sofa's, whatever small thing
    lies on it. (An armchair backed against a sofa's back stays a chair.)"""
    for o in lower_seats_beside(region, regions, max_rise=_SIDE_TABLE_RISE, backed_only=True):
        rel = region.center[:2] - o.center[:2]
        by_arm = abs(rel @ o.width_axis) > 0.5 * o.width and rel @ o.backrest_dir < 0.5 * o.depth + _BACK_DEPTH
        if by_arm and (region.backrest_dir is None or region.backrest_dir @ -rel > _BACK_TOWARD * np.linalg.norm(rel)):
            return True
    return False


def _split_back(region: SeatRegion, regions: list[SeatRegion]) -> SeatRegion | None:
    """The high backless region that is this low backless region's back split off its object, or None: a
    barrel chair's round back, segmented apart from its seat, shows its top rim as a narrow "bar stool"
    ``_SPLIT_BACK`` over and beside the seat. A bar stool's seat over its footrest is not (``_under_a_seat``:
    it covers the footrest's centre)."""
    if region.backrest_dir is not None or region.center[2] > _HIGH_SEAT:
        return None
    lo, hi, reach = _SPLIT_BACK
    for o in regions:
        if o is region or o.backrest_dir is not None or o.center[2] <= _HIGH_SEAT or \
                not lo <= o.center[2] - region.center[2] <= hi:
            continue
        beside = np.any(np.abs(o.surface.local(region.center[None, :2])[0]) > o.surface.half)
        if beside and np.linalg.norm(o.center[:2] - region.center[:2]) <= reach:
            return o
    return None


def _part_of_a_top(region: SeatRegion, tops: list) -> bool:
    """Whether a high backless seat region (a "bar stool") lies level with a table or counter top beside it,
    within ``_TOP_LEVEL`` of its height and of its edge: a fragment of a sparsely scanned table, split off
    its object. A bar stool's seat stands at least 0.15 m under the counter it faces (``_TOP_RISE``)."""
    if region.backrest_dir is not None or region.center[2] <= _HIGH_SEAT:
        return False
    xy = region.surface.xy
    for t in tops:
        if t is region.surface or abs(t.height - region.center[2]) > _TOP_LEVEL[0]:
            continue
        beyond = np.clip(np.abs(t.local(xy)) - t.half, 0.0, None)
        if float(np.min(np.linalg.norm(beyond, axis=1))) <= _TOP_LEVEL[1]:
            return True
    return False


def _seen_better(region: SeatRegion, regions: list[SeatRegion]) -> bool:
    """Whether another region (of another object: a seat split between two pieces) holds the
    same place, ``_SAME_PLACE`` metres from it at the same height, seen by more points."""
    n = len(region.surface.xy)
    for k, o in enumerate(regions):
        if o is region or abs(o.center[2] - region.center[2]) > 0.05 or \
                np.linalg.norm(o.center[:2] - region.center[:2]) > _SAME_PLACE:
            continue
        m = len(o.surface.xy)
        if m > n or (m == n and k < next(i for i, r in enumerate(regions) if r is region)):
            return True
    return False


def _facing_top(region: SeatRegion, tops: list, *, reach_out: float = _TOP_REACH[0]) -> np.ndarray | None:
    """(2,) unit xy a backless seat (stool, bench) faces when it stands at a counter or table, else None.

    A top (of any object: a stool merged with its counter keeps it) ``_TOP_RISE`` higher than the seat, whose rectangle the seat's
    centre lies at most ``reach_out`` (default ``_TOP_REACH[0]``) outside of (or ``_TOP_REACH[1]``
    inside of, tucked under it), is what a person on the stool faces: the direction into the
    rectangle across its nearest edge. The nearest such top wins.
    """
    c = region.center
    best, best_out = None, np.inf
    for t in tops:
        if not _TOP_RISE[0] <= t.height - c[2] <= _TOP_RISE[1]:
            continue
        loc = t.local(c[None, :2])[0]
        beyond = np.abs(loc) - t.half  # per rectangle axis: how far outside its edge (negative: inside)
        k = int(np.argmax(beyond))
        out = float(beyond[k])
        if -_TOP_REACH[1] <= out <= reach_out and np.all(beyond[1 - k] <= _TOP_REACH[0] - 0.1) and out < best_out:
            best, best_out = -np.sign(loc[k] or 1.0) * t.axes[k], out
    return best


def _places(region: SeatRegion, room_xy: np.ndarray, facing: np.ndarray | None = None
            ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(center (3,), forward (3,), size (2,)) of each place of a seat region (``facing``: see ``_facing_top``)."""
    c = region.center
    if region.backrest_dir is not None:
        fwd = -region.backrest_dir if facing is None else facing
    elif facing is not None and region.kind == "stool":
        fwd = facing
    elif region.kind == "stool":
        fwd = room_xy - c[:2]
        if np.linalg.norm(fwd) < 1e-6:
            fwd = np.array([1.0, 0.0])
    else:  # a backless bench faces across its length: toward the table it stands at, else the room's centre
        normal = np.array([-region.width_axis[1], region.width_axis[0]])
        toward = facing if facing is not None else room_xy - c[:2]
        fwd = normal if normal @ toward >= 0 else -normal
    forward = np.array([fwd[0], fwd[1], 0.0]) / np.linalg.norm(fwd)
    n = region.places
    step = region.width / n
    out = []
    for i in range(n):
        offset = (-0.5 * region.width + (i + 0.5) * step) * region.width_axis
        center = np.array([c[0] + offset[0], c[1] + offset[1], c[2]])
        out.append((center, forward, np.array([step, region.depth])))
    return out


def seats_table(doc: SeatsDocument, *, file=None) -> None:
    """Print a short human table of a seats document (rich) to ``file`` (default stdout)."""
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"{len(doc.seats)} seats in {doc.input}")
    for name in ("id", "object", "kind", "center (m)", "forward", "height", "backrest", "conf."):
        table.add_column(name)
    for s in doc.seats:
        table.add_row(str(s.id), str(s.object_id), s.kind, " ".join(f"{v:.2f}" for v in s.center),
                      f"{np.degrees(s.yaw):.0f} deg", f"{s.height:.2f}", "yes" if s.has_backrest else "no",
                      f"{s.confidence:.2f}")
    Console(file=file).print(table)
