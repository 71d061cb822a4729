"""Horizontal surfaces of one object, and which of them a person can sit on.

Per object: a height histogram of the points whose normals point up finds horizontal
surfaces (a board seen from both sides gives its top); each surface is a connected patch of
a 2-D occupancy grid at that height, with an oriented rectangle (minimum-area rectangle of
its points, or the object's frame where that fits it as tightly: the two perpendicular
directions its upright faces' normals take, ``_object_axes``, ``_snaps``). An L-shaped patch
(a sectional's seat) is cut into straight parts in the object's frame, either
way round the corner (``_straight_parts``), and each part with a backrest faces into the L:
its front is the side bordering the L's empty inside, whatever its ends show (``_with_fronts``).
A seat with a backrest reaches from its front edge (where most of its width ends) to the
backrest's face (where most of its width has it: cushions leaning on part of it stand in front).
A hidden-seat strip as long as two seats is two strips. A seat region is a patch at seat
height, large enough, with support below and clear space above (a backless top with anything
standing on it is a side table). Raised points along one side, spanning at least half the
seat's width, make a backrest (a lamp at a side table's edge does not); the seat faces away
from it (along a long side of an elongated seat, square to a straight back's line on a ragged
one). Raised points along both lateral sides make armrests (the place lies between them). A
region that, past its seen surface, reaches over another part of the same patch is cut back
at it; a region beside another and higher (an arm's top, a side table against an arm) is
dropped, and so is a region with a board of its object over its middle, or boxed in by its
object's panels rising higher than any armrest behind it and at both sides (a shelf's lowest
board, its upper boards unseen).

Failure cases: which straight part an L's corner square belongs to is a convention (the
cut that holds whole places, by ``_MODULE_MARGIN``; else the larger part first), and a part
seen short of its end (cushions, occlusion) may take the other cut; a side table with
nothing on it, or only a book, is a stool (as a backless top it is one) unless it stands by a
sofa's or armchair's arm (``seats._side_table``); a nightstand whose neighbour's headboard fell
into its object along its whole side gets that as a backrest and reads as a chair; a partly seen seat is guessed 0.40 m deep in front
of its back, so a chair pushed far under a table may lie more than 10 cm off; a bar stool
whose seat shows only as a strip (the rest under a counter's overhang) is not found; a seat
seen by fewer than ``min_peak_points`` up-facing points (far from the scan path) is not found.

Everything is in the world frame (metres, +Z up, floor z = 0).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.spatial import ConvexHull, QhullError

from scenesit.conventions import PLACE_WIDTH, n_places


_MODULE_MARGIN = 0.25  # places: an L is cut the other way only when its parts are this much nearer whole places
# (seen lengths are short of the true ones where cushions or occlusion hide a part's end)


@dataclass(frozen=True)
class SurfaceParams:
    """Thresholds of surface finding and seat tests (lengths in metres)."""

    max_tilt_deg: float = 25.0  # a point is "horizontal" when its normal is within this of +Z
    bin: float = 0.01  # height histogram bin
    slab_half: float = 0.03  # half thickness of the slab taken around a histogram peak
    board_thickness: float = 0.06  # a peak this little above a stronger one is the same board's top
    cell: float = 0.025  # smallest 2-D occupancy cell of a slab
    max_cell: float = 0.07  # largest one (sparse scans)
    cell_per_spacing: float = 3.0  # cell = this x the median point spacing of the object, within limits
    min_peak_points: int = 25  # fewer horizontal points at one height is not a surface
    straight_max_fill: float = 0.9  # a long patch filling less of its rectangle than this ...
    straight_min_length: float = 1.0  # ... (this long at least) may be an L or U: split into straight parts ...
    straight_min_side: float = 0.3  # ... each at least this deep ...
    straight_min_part: float = 0.4  # ... and this long
    straight_min_stub: float = 0.15  # an L's second arm is seen at least this far past the first part
    seat_z: tuple[float, float] = (0.28, 0.87)  # seat heights (0.30-0.85 with noise margin)
    low_seat_top: float = 0.6  # a seat higher than this (a bar stool, a high chair) ...
    high_seat_max_side: float = 0.6  # ... is at most this long (a larger top that high is a table or counter)
    min_side: float = 0.22  # smallest seen seat side (a place is 0.30; scans see seats in part)
    full_side: float = 0.30  # seats seen smaller than this get a lower confidence
    partial_min_side: float = 0.08  # a strip this deep (seat top mostly hidden) ...
    partial_width: tuple[float, float] = (0.35, 0.65)  # ... this wide, with a backrest behind it, ...
    partial_depth: float = 0.40  # ... is a seat this deep, guessed ...
    partial_confidence: float = 0.35  # ... with this confidence
    high_partial: tuple[float, float] = (0.15, 0.25)  # a high strip (a bar stool's) this deep and this wide at least ...
    high_partial_depth: float = 0.3  # ... with a backrest behind it is a seat this deep, guessed
    clear_above: tuple[float, float] = (0.07, 0.25)  # above the seat, this band must be empty
    clear_core: float = 0.6  # fraction of each side of the seat that must be clear (central part)
    max_blocked: float = 0.3  # largest fraction of blocked central columns
    backless_core: float = 0.7  # a backless top (stool, bench) has nothing standing on this much of each side ...
    backless_max_blocked: float = 0.03  # ... (at most this fraction of its columns blocked): else it is a side table
    backless_band: tuple[float, float] = (0.06, 0.20)  # things standing on a top fill this band above it (a counter's overhang over a bar stool lies higher)
    support_below: float = 0.10  # an object point this far below the seat is its support
    rise_band: float = 0.15  # backrest / armrest points lie this close to a seat edge
    back_reach: float = 0.3  # a backrest stands within this beyond the seen seat's edge (seats seen in part)
    min_rectangularity: float = 0.95  # a seat this rectangular (hull area / rectangle area) ...
    min_aspect: float = 1.35  # ... or this elongated (long side / short side: then along a long side) has its backrest along a side
    snap_deg: float = 25.0  # on other seats a backrest direction this close to a rectangle axis takes the axis ...
    snap_round_deg: float = 12.0  # ... or only this close where it is the opposite of a tub back's opening
    elongated_min_rectangularity: float = 0.8  # an elongated seat at least this rectangular has its back along a long side
    straight_back_length: float = 0.25  # a backrest's raised points along a line this long ...
    straight_back_ratio: float = 0.2  # ... spread across it less than this fraction of it: a straight back
    back_over_arm: float = 0.08  # a backrest rises at least this much higher than armrests
    backrest_z: tuple[float, float] = (0.10, 0.55)  # backrest band above the seat
    backrest_min_fraction: float = 0.15  # raised points behind the seat, per point of the seat itself
    backrest_min_rise: float = 0.18  # a backrest rises at least this high above the seat ...
    back_span_bins: int = 10  # ... and spans its width: of this many bins across the seat ...
    back_min_span: float = 0.5  # ... at least this share hold its raised points
    armrest_z: tuple[float, float] = (0.08, 0.35)  # armrest band above the seat
    armrest_min_fraction: float = 0.08  # raised points at one lateral side, per point of the seat
    arm_search: float = 0.9  # armrests are looked for this far beyond the seen seat's side ...
    arm_front: float = 0.6  # ... beside this front share of its depth
    table_z: float = 0.65  # a large top above this is a table
    table_min_area: float = 0.2  # square metres
    table_min_side: float = 0.45  # a table top is at least this deep (a sofa's back top is not)
    low_table_depth: float = 0.58  # backless tops deeper than this and ...
    low_table_width: float = 0.85  # ... longer than this are (coffee) tables
    shelf_height: float = 1.2  # objects taller than this with several boards are shelves
    max_rise_above_seat: float = 0.9  # a seat's object never rises higher above it (high backs: 0.75)
    sofa_min_depth: float = 0.33  # a seat two places long with a backrest is at least this deep (else a shelf's board)
    board_above_z: tuple[float, float] = (0.25, 0.9)  # a shelf board over a "seat" lies in this band above it
    board_above_core: float = 0.6  # fraction of each side of the seat searched for a board above (central part)
    board_above_cells: int = 4  # the central part is split into this many cells per side ...
    board_above_fraction: float = 0.5  # ... and a board covers at least this fraction of them
    roof_fraction: float = 0.3  # a seen seat patch with furniture over this share of its points in the band above ...
    roof_min_points: int = 10  # ... (its points inside its edges, this many at least; else all of them) is roofed
    side_max_rise: float = 0.5  # an armrest never rises this high above the seat: panels this high behind and at both sides ...
    side_reach: float = 0.15  # ... (within this beyond the seat's edges; the sides beside its front half) ...
    side_min_points: int = 5  # ... seen by this many points each, box in a shelf's board
    shelf_boards: int = 3  # ... at this many heights, each at least ...
    shelf_board_area: float = 0.08  # ... this large (square metres) ...
    frame_upright_deg: float = 15.0  # an object's upright faces: normals within this of horizontal ...
    frame_window_deg: float = 5.0  # ... this close to its frame's directions ...
    frame_min_share: float = 0.35  # ... this share of them at least, else it has no frame (``_object_axes``)
    edge_bin: float = 0.1  # a seat's front edge and its backrest's face are found per this much of its width
    frame_snap_deg: float = 30.0  # a patch's rectangle this close to its object's frame ...
    frame_snap_area: float = 1.1  # ... and at most this much larger in it takes the frame (``_snaps``)
    shelf_board_gap: float = 0.15  # ... and this far above the next lower one (a back's top and its frame are one level)


@dataclass(frozen=True)
class Occupancy:
    """Boolean voxel grid of the scan's furniture points (structure removed).

    Attributes:
        origin: (3,) float64, world frame, metres: corner of voxel (0, 0, 0).
        voxel: edge length, metres.
        grid: (nx, ny, nz) bool.
    """

    origin: np.ndarray
    voxel: float
    grid: np.ndarray

    def occupied(self, xyz: np.ndarray) -> np.ndarray:
        """(n,) bool: whether each (n, 3) world point falls in an occupied voxel."""
        ijk = np.floor((xyz - self.origin) / self.voxel).astype(np.int64)
        inside = np.all((ijk >= 0) & (ijk < np.array(self.grid.shape)), axis=1)
        out = np.zeros(len(xyz), dtype=bool)
        i = ijk[inside]
        out[inside] = self.grid[i[:, 0], i[:, 1], i[:, 2]]
        return out


@dataclass
class Surface:
    """A horizontal patch of one object.

    Attributes:
        height: metres above the floor (median z of its points).
        center: (2,) float64, world xy of the rectangle center.
        axes: (2, 2) float64, rows u, v: unit xy axes of the rectangle.
        half: (2,) float64, half extents along u and v, metres.
        fill: fraction of the rectangle covered by the patch's cells.
        rectangularity: convex hull area / rectangle area (1 for a rectangle, pi/4 for a disk).
        xy: (k, 2) float64, the patch's points.
        front: (2,) float64 unit xy, for a straight part of an L- or U-shaped patch: toward
            its side that borders the patch's empty inside (the side a sectional's part
            faces); else None.
        framed: whether ``axes`` are its object's frame (``_object_axes``: box-built furniture).
    """

    height: float
    center: np.ndarray
    axes: np.ndarray
    half: np.ndarray
    fill: float
    rectangularity: float
    xy: np.ndarray
    front: np.ndarray | None = None
    framed: bool = False

    @property
    def area(self) -> float:
        """Rectangle area, square metres."""
        return float(4.0 * self.half[0] * self.half[1])

    def local(self, xy: np.ndarray) -> np.ndarray:
        """(n, 2) coordinates of world xy points along (u, v), from the center."""
        return (xy - self.center) @ self.axes.T


@dataclass
class SeatRegion:
    """A sittable surface found on an object (before splitting into places).

    Attributes:
        surface: the horizontal patch.
        width_axis: (2,) unit xy along the seat width (along the backrest).
        width, depth: metres.
        center: (3,) world center of the sittable part (between armrests, in front of the backrest).
        backrest_dir: (2,) unit xy from the center toward the backrest, or None.
        armrests: whether raised points stand at both lateral sides.
        confidence: in [0, 1].
        kind: chair, stool, sofa or bench.
    """

    surface: Surface
    width_axis: np.ndarray
    width: float
    depth: float
    center: np.ndarray
    backrest_dir: np.ndarray | None
    armrests: bool
    confidence: float
    kind: str = "other"

    @property
    def places(self) -> int:
        """Places along the width: one for chairs and stools, ``n_places(width)`` otherwise."""
        return 1 if self.kind in ("chair", "stool") else n_places(self.width)


@dataclass
class ObjectAnalysis:
    """What one object is and where one can sit on it."""

    kind: str
    surfaces: list[Surface] = field(default_factory=list)
    seats: list[SeatRegion] = field(default_factory=list)


def analyze_object(points: np.ndarray, normals: np.ndarray, occupancy: Occupancy | None,
                   params: SurfaceParams = SurfaceParams()) -> ObjectAnalysis:
    """Find an object's horizontal surfaces, its seat regions and its kind.

    Args:
        points: (n, 3) float64, world frame, metres: the object's points.
        normals: (n, 3) float64, unit (sign ignored).
        occupancy: furniture occupancy of the whole scan for the clear-space test (None: the
            object's own points only).
        params: thresholds.

    Returns:
        The analysis; ``kind`` is chair, stool, sofa, bench, table, shelf or other.
    """
    cell = _cell_size(points, params)
    surfaces = _horizontal_surfaces(points, normals, cell, params, _object_axes(normals, params))
    scan_wide = occupancy is not None
    if not scan_wide:
        occupancy = own_occupancy(points)
    regions = [r for s in surfaces if (r := _seat_region(s, points, occupancy, params)) is not None]
    regions = _drop_armrest_tops(regions)
    regions = _clip_to_neighbours(regions)
    # A board of the object itself over a "seat" makes it a shelf's lower board: nothing one
    # sits on has its own parts above the middle of its seat (backrest and armrests stand at its edges).
    own = (own_occupancy(points) if scan_wide else occupancy) if regions else None
    boarded = [r for r in regions
               if _board_above(r, points, params) or _boxed_in(r, points, params) or _roofed(r, own, params)]
    regions = [r for r in regions if not any(r is b for b in boarded)]
    kind = _object_kind(points, surfaces, regions, params)
    if boarded and not regions and len(points) and points[:, 2].max() > params.shelf_height:
        kind = "shelf"
    if kind in ("table", "shelf"):
        regions = []
    return ObjectAnalysis(kind=kind, surfaces=surfaces, seats=regions)


def own_occupancy(points: np.ndarray, voxel: float = 0.04) -> Occupancy:
    """Occupancy grid of some points alone, ``voxel`` metres."""
    origin = points.min(axis=0) - voxel
    ijk = np.floor((points - origin) / voxel).astype(np.int64)
    grid = np.zeros(ijk.max(axis=0) + 2, dtype=bool)
    grid[ijk[:, 0], ijk[:, 1], ijk[:, 2]] = True
    return Occupancy(origin=origin, voxel=voxel, grid=grid)


def _cell_size(points: np.ndarray, p: SurfaceParams) -> float:
    """2-D grid cell for this object: a few point spacings, so sparse scans still connect."""
    from scipy.spatial import cKDTree

    if len(points) < 3:
        return p.cell
    sample = points[:: max(1, len(points) // 2000)]
    dist, _ = cKDTree(points).query(sample, k=2)
    return float(np.clip(p.cell_per_spacing * np.median(dist[:, 1]), p.cell, p.max_cell))


def _object_axes(normals: np.ndarray, p: SurfaceParams) -> np.ndarray | None:
    """(2, 2) rows u, v: the horizontal frame of an object's upright faces (backs, arms, sides), or None.

    Box-built furniture has its upright faces on two perpendicular directions: their normals'
    azimuths, times four, pile up at one angle (a circular histogram's peak, refined by the
    circular mean near it). None when fewer than ``frame_min_share`` of the upright normals lie
    within ``frame_window_deg`` of that frame (round or ragged objects).
    """
    upright = np.abs(normals[:, 2]) < np.sin(np.radians(p.frame_upright_deg))
    if np.count_nonzero(upright) < p.min_peak_points:
        return None
    a = 4.0 * np.arctan2(normals[upright, 1], normals[upright, 0])
    hist = np.bincount(((a + np.pi) / (2 * np.pi) * 90).astype(np.int64) % 90, minlength=90).astype(float)
    hist = sum(np.roll(hist, k) for k in (-2, -1, 0, 1, 2))
    peak = (np.argmax(hist) + 0.5) / 90 * 2 * np.pi - np.pi
    diff = np.angle(np.exp(1j * (a - peak)))
    near = np.abs(diff) < np.radians(4 * p.frame_window_deg)
    if np.count_nonzero(near) < p.frame_min_share * len(a):
        return None
    angle = 0.25 * (peak + float(np.mean(diff[near])))
    return np.array([[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]])


def _horizontal_surfaces(points: np.ndarray, normals: np.ndarray, cell: float,
                         p: SurfaceParams, frame: np.ndarray | None = None) -> list[Surface]:
    """Horizontal patches, from peaks of the height histogram of up-facing points (``frame``: the
    object's, ``_object_axes``, for L- and U-shaped patches)."""
    flat = np.abs(normals[:, 2]) > np.cos(np.radians(p.max_tilt_deg))
    z = points[flat, 2]
    if len(z) < p.min_peak_points:
        return []
    edges = np.arange(z.min() - p.bin, z.max() + 2 * p.bin, p.bin)
    hist = np.convolve(np.histogram(z, edges)[0], [1, 2, 3, 2, 1], mode="same") / 3.0
    peaks = [i for i in range(1, len(hist) - 1)
             if hist[i] >= hist[i - 1] and hist[i] > hist[i + 1] and hist[i] >= p.min_peak_points]
    peaks.sort(key=lambda i: -hist[i])
    taken: list[float] = []
    surfaces: list[Surface] = []
    flat_pts = points[flat]
    for i in peaks:
        h = 0.5 * (edges[i] + edges[i + 1])
        if any(abs(h - t) < 1.5 * p.slab_half for t in taken):
            continue
        # A board seen from both sides (a mesh's faces) peaks at its top and its underside: the top is the surface.
        above = [j for j in peaks if 0 < j - i <= round(p.board_thickness / p.bin) and hist[j] >= 0.5 * hist[i]]
        if above:
            h = 0.5 * (edges[max(above)] + edges[max(above) + 1])
        taken.append(h)
        slab = flat_pts[np.abs(flat_pts[:, 2] - h) < p.slab_half]
        surfaces.extend(_patches(slab, cell, p, frame))
    return surfaces


def _patches(slab: np.ndarray, cell: float, p: SurfaceParams, frame: np.ndarray | None = None) -> list[Surface]:
    """Connected patches of a slab's 2-D occupancy grid (``cell`` metres), each with its rectangle.

    An L- or U-shaped patch is cut into straight parts in ``frame`` (the object's upright faces)
    when given: its own minimum-area rectangle runs diagonally across an L whose ends are hidden
    (cushions, occlusion), and so would the parts cut in it."""
    lo = slab[:, :2].min(axis=0) - 2 * cell
    ij = np.floor((slab[:, :2] - lo) / cell).astype(np.int64)
    img = np.zeros(ij.max(axis=0) + 3, dtype=bool)
    img[ij[:, 0], ij[:, 1]] = True
    # Closing bridges cushion seams and sampling gaps (two cells).
    closed = ndimage.binary_closing(img, structure=np.ones((3, 3)), iterations=2) | img
    labels, n = ndimage.label(closed, structure=np.ones((3, 3)))
    point_label = labels[ij[:, 0], ij[:, 1]]
    out = []
    min_cells = (p.min_side / cell) ** 2 * 0.3
    for k in range(1, n + 1):
        cells = int(np.count_nonzero(labels == k))
        if cells < min_cells:
            continue
        pts = slab[point_label == k]
        if len(pts) < p.min_peak_points:
            continue
        center, axes, half = _rectangle(pts[:, :2])
        in_frame = _rectangle(pts[:, :2], frame) if frame is not None else None
        snapped = in_frame is not None and _snaps(axes, half, frame, in_frame[2], p)
        if snapped:
            center, axes, half = in_frame
        fill = min(1.0, cells * cell ** 2 / max(4 * half[0] * half[1], 1e-9))
        parts = [pts]
        if fill < p.straight_max_fill and 2 * half.max() >= p.straight_min_length:
            if in_frame is not None:
                center, axes, _ = in_frame
            straight = [_surface(part, cell, axes=frame, framed=frame is not None)
                        for part in _straight_parts(pts, center, axes, cell, p)]
            if len(straight) >= 2:
                out.extend(_with_fronts(straight, axes))
                continue
        elif 2 * half.min() < p.min_side and p.partial_width[1] < 2 * half.max() <= 2 * p.partial_width[1]:
            # A strip too long for one hidden seat: the fronts of two chairs tucked side by side.
            along = (pts[:, :2] - center) @ axes[int(np.argmax(half))]
            parts = [pts[along < 0], pts[along >= 0]]
            parts = [q for q in parts if len(q) >= p.min_peak_points] or [pts]
        for part in parts:
            out.append(_surface(part, cell, cells if len(parts) == 1 else None, axes if snapped else None,
                                framed=snapped))
    return out


def _snaps(axes: np.ndarray, half: np.ndarray, frame: np.ndarray, frame_half: np.ndarray, p: SurfaceParams) -> bool:
    """Whether a patch's minimum-area rectangle (``axes``, ``half``) takes its object's ``frame`` instead: the
    two within ``frame_snap_deg`` and the frame's rectangle (``frame_half``) at most ``frame_snap_area`` times
    as large. A small or partly seen patch's own orientation is ill-determined (a stub of an L's hidden arm
    tilts a straight seat's rectangle by 8 degrees); its object's upright faces are not."""
    c, s = abs(float(axes[0] @ frame[0])), abs(float(axes[0] @ frame[1]))
    off = np.degrees(np.arctan2(min(c, s), max(c, s)))   # angle between the two, modulo 90 degrees
    return bool(off <= p.frame_snap_deg and np.prod(frame_half) <= p.frame_snap_area * np.prod(half))


def _with_fronts(parts: list[Surface], axes: np.ndarray, step: float = 0.02) -> list[Surface]:
    """The straight parts of one L- or U-shaped patch, each with its ``front``.

    A sectional's parts face into the L (or U): each part's front is the side that borders
    the empty inside of the L, that is, the part of the patch's bounding rectangle that no
    part covers. Per part and per side (along the patch's rectangle ``axes`` (2, 2)), a line
    just outside the side is sampled every ``step`` metres; the side with the longest stretch
    inside the bounding rectangle and outside every part is the front (a part's end or its
    back borders another part or lies outside). No front where no side borders the inside.
    """
    boxes = [np.percentile(part.xy @ axes.T, [1, 99], axis=0) for part in parts]  # (2, 2) lo / hi per part
    lo, hi = np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)
    out = []
    for box in boxes:
        best, best_len = None, 0.2  # metres: a shorter stretch is a ragged edge, no inside
        for k in (0, 1):
            span = np.arange(box[0, 1 - k], box[1, 1 - k], step)
            for sign, edge in ((-1.0, box[0, k] - 0.1), (1.0, box[1, k] + 0.1)):
                probe = np.zeros((len(span), 2))
                probe[:, k], probe[:, 1 - k] = edge, span
                inside = np.all((probe >= lo) & (probe <= hi), axis=1)
                for o in boxes:
                    inside &= ~np.all((probe >= o[0]) & (probe <= o[1]), axis=1)
                if np.count_nonzero(inside) * step > best_len:
                    best, best_len = sign * axes[k], np.count_nonzero(inside) * step
        out.append(best)
    return [dataclasses.replace(part, front=front) for part, front in zip(parts, out)]


def _surface(pts: np.ndarray, cell: float, cells: int | None = None, axes: np.ndarray | None = None,
             framed: bool = False) -> Surface:
    """The Surface of a patch's points ((k, 3)); ``cells``: its occupied cells (None: count them); ``axes``:
    its rectangle's (None: the minimum-area one), ``framed`` when they are its object's frame."""
    center, axes, half = _rectangle(pts[:, :2], axes)
    if cells is None:
        cells = len(np.unique(np.floor(pts[:, :2] / cell).astype(np.int64), axis=0))
    area = max(4 * half[0] * half[1], 1e-9)
    return Surface(height=float(np.median(pts[:, 2])), center=center, axes=axes, half=half, framed=framed,
                   fill=min(1.0, cells * cell ** 2 / area), rectangularity=_hull_area(pts[:, :2]) / area,
                   xy=pts[:, :2])


def _straight_parts(pts: np.ndarray, center: np.ndarray, axes: np.ndarray, cell: float,
                    p: SurfaceParams) -> list[np.ndarray]:
    """The straight parts of an L- or U-shaped patch (a sectional sofa's seat), or [] when it has one.

    Greedy: the largest axis-aligned rectangle of occupied cells (in the patch's rectangle
    frame) is a part; its cells are removed and the next largest is looked for, while a
    rectangle at least ``straight_min_side`` by ``straight_min_part`` remains. An L may also be
    cut the other way: its second arm takes the corner square (its rectangle grown along its
    length into the first one), the first part keeps the rest. That cut is taken when the
    second arm past the corner is too short to be a part on its own (seen in part, a short
    chaise), or when its parts hold whole places more nearly, by ``_MODULE_MARGIN`` (``_off_module``).
    """
    loc = (pts[:, :2] - center) @ axes.T
    lo = loc.min(axis=0)
    ij = np.floor((loc - lo) / cell).astype(np.int64)
    img = np.zeros(ij.max(axis=0) + 1, dtype=bool)
    img[ij[:, 0], ij[:, 1]] = True
    img = ndimage.binary_closing(np.pad(img, 2), structure=np.ones((3, 3)), iterations=2)[2:-2, 2:-2] | img
    full = img.copy()
    owner = np.full(img.shape, -1, dtype=np.int64)
    rects = []
    for k in range(3):
        r = _largest_rectangle(img)
        if r is None:
            break
        if k >= 1 and not _beside_depth(rects[0], r):
            break  # a gap or a seam across a straight seat, not a second arm
        other = _cut_other_way(full, rects[0], r, cell, p) if k == 1 else []
        if other and (not _valid_part(r, cell, p) or
                      _off_module(other, cell) < _off_module([rects[0], r], cell) - _MODULE_MARGIN):
            rects = other
            break
        if not _valid_part(r, cell, p):
            break
        img[r[0]:r[1], r[2]:r[3]] = False
        rects.append(r)
    if len(rects) < 2:
        return []
    for k, (i0, i1, j0, j1) in enumerate(rects):
        owner[i0:i1, j0:j1] = k
    # Cells left over (corners, ragged edges) go to the nearest part.
    _, idx = ndimage.distance_transform_edt(owner < 0, return_indices=True)
    nearest = owner[idx[0], idx[1]]
    lab = nearest[ij[:, 0], ij[:, 1]]
    return [pts[lab == k] for k in range(len(rects)) if np.count_nonzero(lab == k) >= p.min_peak_points]


def _off_module(rects: list[tuple[int, int, int, int]], cell: float) -> float:
    """How far the lengths of an L's two parts (the first, and the arm across it: rectangles of
    cells) are from whole numbers of places (``PLACE_WIDTH``), summed.

    Sectionals are built from whole seat modules: of the two ways to cut an L, the one whose
    parts hold whole places is the one its maker drew.
    """
    first, arm = rects
    axis = 0 if first[1] - first[0] >= first[3] - first[2] else 1  # the first part's length runs along it
    ext = (lambda r, a: (r[1] - r[0]) if a == 0 else (r[3] - r[2]))
    lengths = [ext(first, axis) * cell / PLACE_WIDTH, ext(arm, 1 - axis) * cell / PLACE_WIDTH]
    return float(sum(abs(x - max(1.0, round(x))) for x in lengths))


def _beside_depth(first: tuple[int, int, int, int], r: tuple[int, int, int, int]) -> bool:
    """Whether rectangle ``r`` lies beyond ``first`` across its length (an arm of an L or U), not
    beyond one of its ends (the rest of the same straight seat, past a seam)."""
    along_i = first[1] - first[0] >= first[3] - first[2]  # first's length runs along i
    return _touches_along(first, r, axis=1 if along_i else 0)


def _valid_part(r: tuple[int, int, int, int], cell: float, p: SurfaceParams) -> bool:
    """Whether a rectangle of cells (i0, i1, j0, j1) is large enough to be a straight part."""
    sides = sorted(((r[1] - r[0]) * cell, (r[3] - r[2]) * cell))
    return sides[0] >= p.straight_min_side and sides[1] >= p.straight_min_part


def _cut_other_way(img: np.ndarray, first: tuple[int, int, int, int], stub: tuple[int, int, int, int],
                   cell: float, p: SurfaceParams) -> list[tuple[int, int, int, int]]:
    """[first shortened, stub grown through the corner] when both are parts, else [].

    ``stub`` (the largest rectangle left beside ``first``) must be a seat deep across its
    arm; it grows along the arm (rows or columns at least 80 % occupied in ``img``) through ``first``,
    and ``first`` keeps what lies beyond the grown stub's far side.
    """
    i0, i1, j0, j1 = stub
    along_i = (i1 - i0) <= (j1 - j0)  # the arm runs along i when the stub is wider across j ...
    if (i1 - i0) * cell >= p.straight_min_side and (j1 - j0) * cell >= p.straight_min_side:
        along_i = _touches_along(first, stub, axis=0)
    if ((i1 - i0) if along_i else (j1 - j0)) * cell < p.straight_min_stub:
        return []  # a ragged edge along the first part, no arm's end
    full = 0.8  # a row counts as occupied with this share of its cells (ragged edges)
    if along_i:
        while i0 > 0 and img[i0 - 1, j0:j1].mean() >= full:
            i0 -= 1
        while i1 < img.shape[0] and img[i1, j0:j1].mean() >= full:
            i1 += 1
    else:
        while j0 > 0 and img[i0:i1, j0 - 1].mean() >= full:
            j0 -= 1
        while j1 < img.shape[1] and img[i0:i1, j1].mean() >= full:
            j1 += 1
    grown = (i0, i1, j0, j1)
    a0, a1, b0, b1 = first
    if along_i:  # the stub crosses first's j range: first keeps the j side away from it
        rest = (a0, a1, j1, b1) if b1 - j1 >= j0 - b0 else (a0, a1, b0, j0)
    else:
        rest = (i1, a1, b0, b1) if a1 - i1 >= i0 - a0 else (a0, i0, b0, b1)
    if not (_valid_part(grown, cell, p) and _valid_part(rest, cell, p)):
        return []
    return [rest, grown]


def _touches_along(first: tuple[int, int, int, int], stub: tuple[int, int, int, int], *, axis: int) -> bool:
    """Whether ``stub`` lies beside ``first`` along ``axis`` (beyond its i range for axis 0)."""
    if axis == 0:
        return stub[1] <= first[0] or stub[0] >= first[1]
    return stub[3] <= first[2] or stub[2] >= first[3]


def _largest_rectangle(img: np.ndarray) -> tuple[int, int, int, int] | None:
    """(i0, i1, j0, j1) of the largest all-True axis-aligned rectangle of a 2-D bool image, or None."""
    best, out = 0, None
    heights = np.zeros(img.shape[1], dtype=np.int64)
    for i in range(img.shape[0]):
        heights = np.where(img[i], heights + 1, 0)
        stack: list[int] = []
        for j in range(len(heights) + 1):
            h = heights[j] if j < len(heights) else 0
            while stack and heights[stack[-1]] >= h:
                top = stack.pop()
                left = stack[-1] + 1 if stack else 0
                area = heights[top] * (j - left)
                if area > best:
                    best, out = int(area), (i - int(heights[top]) + 1, i + 1, left, j)
            stack.append(j)
    return out


def _hull_area(xy: np.ndarray) -> float:
    """Area of the convex hull of 2-D points (0 when degenerate), square metres."""
    try:
        return float(ConvexHull(xy).volume)
    except (QhullError, ValueError):
        return 0.0


def _rectangle(xy: np.ndarray, axes: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Oriented rectangle of 2-D points: center (2,), axes (2, 2) rows u, v, half extents (2,).

    The orientation is ``axes`` when given, else the minimum-area rectangle of the convex hull
    (rotating calipers); the extents are robust percentiles so that a few stray points do not grow it.
    """
    if axes is None:
        angle = 0.0
        try:
            hull = xy[ConvexHull(xy).vertices]
            edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
            angles = np.unique(np.round(np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2), 4))
            best = np.inf
            for a in angles:
                rot = np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
                loc = hull @ rot.T
                area = np.prod(loc.max(axis=0) - loc.min(axis=0))
                if area < best:
                    best, angle = area, a
        except (QhullError, ValueError):
            pass  # collinear or too few points: keep the axis-aligned frame
        axes = np.array([[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]])
    loc = xy @ axes.T
    lo, hi = np.percentile(loc, [0.5, 99.5], axis=0)
    return 0.5 * (lo + hi) @ axes, axes, 0.5 * (hi - lo)


def _seat_region(s: Surface, points: np.ndarray, occ: Occupancy, p: SurfaceParams) -> SeatRegion | None:
    """The seat region of a surface, or None when it is not sittable."""
    shallow = 2 * s.half.min() < p.min_side  # only a strip seen (the rest hidden, e.g. under a table)
    if not p.seat_z[0] <= s.height <= p.seat_z[1] or 2 * s.half.min() < p.partial_min_side:
        return None
    high = s.height > p.low_seat_top
    if shallow and not high and not p.partial_width[0] <= 2 * s.half.max() <= p.partial_width[1]:
        return None  # a guessed seat is a chair's, tucked under a table ...
    if shallow and high and not (2 * s.half.min() >= p.high_partial[0]
                                 and p.high_partial[1] <= 2 * s.half.max() <= p.high_seat_max_side):
        return None  # ... or a bar stool's, its own low back or a counter hiding the rest (a thinner high strip is a board)
    if s.height > p.low_seat_top and 2 * s.half.max() > p.high_seat_max_side:
        return None  # a counter or table top
    if np.count_nonzero(points[:, 2] < s.height - p.support_below) < 5 and not _support_seen(s, occ, p):
        return None  # nothing holds it up
    near = _near_points(s, points, p.back_reach + 0.05)
    rel, dz = near[:, :2] - s.center, near[:, 2] - s.height
    slab = s.xy - s.center
    back_dir = _backrest_direction(s, slab, rel, dz, p)
    if back_dir is not None and s.front is not None:
        back_dir = -s.front  # a sectional's part: its back runs along the L's outside, whatever its ends show
    if back_dir is not None and not _back_spans(back_dir, slab, rel, dz, p):
        back_dir = None  # a lamp on a nightstand, a headboard's end beside it: no backrest
    if shallow and back_dir is None:
        return None  # a strip without a backrest is no evidence of a seat
    if back_dir is None:  # no backrest: the width runs along the long side
        depth_axis = s.axes[1 - int(np.argmax(s.half))]
    else:
        depth_axis = back_dir
    frame = np.array([[depth_axis[1], -depth_axis[0]], depth_axis])  # rows: width axis, depth axis (+ to the back)
    (l_lo, d_lo), (l_hi, d_hi) = np.percentile(slab @ frame.T, [0.5, 99.5], axis=0)
    loc = rel @ frame.T
    armrests = False
    if back_dir is not None:
        # The sittable part ends at the backrest's front face (the seat board may run under it).
        d_hi = _backrest_face(loc, dz, l_lo, l_hi, d_hi, p)
        # The front edge is where most of the width ends (a stub of an L's hidden arm juts past it).
        fronts = _edge_per_bin(slab @ frame.T, 1.0, p)
        if len(fronts) >= 3:
            d_lo = float(np.median(fronts))
        # Armrests bound the place, also where the scan missed part of the seat between them.
        above = points[points[:, 2] > s.height + p.armrest_z[0]]
        aloc, adz = (above[:, :2] - s.center) @ frame.T, above[:, 2] - s.height
        # Beside the seat's front part: arms run its whole depth, a cushion leans on the backrest.
        beside = (aloc[:, 1] > d_lo) & (aloc[:, 1] < d_lo + p.arm_front * (d_hi - d_lo))
        arm_lo, arm_hi = _armrest_faces(aloc[beside, 0], adz[beside], l_lo, l_hi, len(s.xy), p)
        armrests = arm_lo is not None and arm_hi is not None
        l_lo = l_lo if arm_lo is None else arm_lo
        l_hi = l_hi if arm_hi is None else arm_hi
        # a chair tucked under a table: the top hides its seat's front over most of its width, so the seen
        # front edge lies a strip's depth from the backrest although a few bins reach further
        shallow = shallow or (not high and d_hi - d_lo < p.min_side
                              and p.partial_width[0] <= l_hi - l_lo <= p.partial_width[1])
        if shallow:  # guess the hidden front part: a usual seat depth in front of the backrest
            d_lo = min(d_lo, d_hi - (p.high_partial_depth if high else p.partial_depth))
    width, depth = l_hi - l_lo, d_hi - d_lo
    if min(width, depth) < p.min_side:
        return None
    if s.height > p.low_seat_top and max(width, depth) > p.high_seat_max_side:
        return None  # high seats are single places (bar stools, high chairs)
    xy = s.center + np.array([0.5 * (l_lo + l_hi), 0.5 * (d_lo + d_hi)]) @ frame
    if not _clear_above(s, xy, frame[0], width, depth, occ, p):
        return None
    if back_dir is None and not _clear_above(s, xy, frame[0], width, depth, occ, p,
                                             core=p.backless_core, max_blocked=p.backless_max_blocked,
                                             band=p.backless_band, inset=2 * occ.voxel):
        return None  # something stands on a backless top: a side table's lamp or cup
    return SeatRegion(surface=s, width_axis=frame[0].copy(), width=float(width), depth=float(depth),
                      center=np.array([xy[0], xy[1], s.height]), backrest_dir=back_dir,
                      armrests=armrests,
                      confidence=p.partial_confidence if shallow else _confidence(s, width, depth, p))


def _confidence(s: Surface, width: float, depth: float, p: SurfaceParams) -> float:
    """In [0, 1]: how completely the seat was seen (patch fill, and size against a full place)."""
    size = min(1.0, min(width, depth) / p.full_side)
    return float(np.clip((0.5 + 0.5 * s.fill) * size, 0.0, 1.0))


def _support_seen(s: Surface, occ: Occupancy, p: SurfaceParams) -> bool:
    """Whether any furniture voxel lies under the surface (a pedestal split off by occlusion)."""
    a = np.arange(-s.half[0], s.half[0] + 1e-9, occ.voxel / 2)
    b = np.arange(-s.half[1], s.half[1] + 1e-9, occ.voxel / 2)
    aa, bb = np.meshgrid(a, b, indexing="ij")
    xy = s.center + np.column_stack([aa.ravel(), bb.ravel()]) @ s.axes
    zs = np.arange(0.05, s.height - p.support_below, occ.voxel / 2)
    if len(zs) == 0:
        return False
    xyz = np.column_stack([np.tile(xy, (len(zs), 1)), np.repeat(zs, len(xy))])
    return bool(occ.occupied(xyz).any())


def _near_points(s: Surface, points: np.ndarray, margin: float) -> np.ndarray:
    """Object points above the surface whose xy lies in its rectangle grown by ``margin``."""
    above = points[points[:, 2] > s.height + 0.05]
    loc = s.local(above[:, :2])
    keep = np.all(np.abs(loc) <= s.half + margin, axis=1)
    return above[keep]


def _backrest_direction(s: Surface, slab: np.ndarray, rel: np.ndarray, dz: np.ndarray,
                        p: SurfaceParams) -> np.ndarray | None:
    """(2,) unit xy from the seat toward its backrest, or None when there is none.

    Sweeps directions; for each, sums the heights of the raised points just beyond the
    seat's edge in that direction (within the seat's lateral extent). On a rectangular (or
    elongated) seat the backrest is the side, of the two beside the best direction, whose
    edge band weighs more (straight backs); a round seat takes the direction opposite the
    opening of the raised points (tub backs), snapped to the nearest axis of the seat's rectangle
    when that is its object's frame (``Surface.framed``: box-built furniture, whose backs stand along
    its upright faces; a ragged patch between a corner sofa's back and its arm opens diagonally).
    A backrest needs enough points, compared with the seat's own, rising high enough.

    Args:
        s: the seat surface.
        slab: (k, 2) seat points, xy relative to ``s.center``.
        rel: (m, 2) raised points nearby, xy relative to ``s.center``.
        dz: (m,) their heights above the seat, metres.
        p: thresholds.
    """
    keep = (dz > p.backrest_z[0]) & (dz < p.backrest_z[1])
    rel, dz = rel[keep], dz[keep]
    if len(rel) < 8:
        return None
    angles = np.radians(np.arange(0.0, 360.0, 5.0))
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    band = _edge_band(dirs, slab, rel, p)
    counts = band.sum(axis=0)
    # Height-weighted: a backrest rises higher than the armrests beside the seat.
    best = int(np.argmax((band * dz[:, None]).sum(axis=0)))
    pts = band[:, best]
    if counts[best] < max(8, p.backrest_min_fraction * len(slab)) or \
            np.percentile(dz[pts], 90) <= p.backrest_min_rise:
        return None
    axes = np.vstack([s.axes, -s.axes])
    aspect = s.half.max() / max(s.half.min(), 1e-9)
    direction, snap = dirs[best], p.snap_deg
    if aspect >= p.min_aspect and s.rectangularity >= p.elongated_min_rectangularity:
        # An elongated seat (a sofa's, a bench's) has its back along a long side, whatever
        # stands at its ends (a high arm, a side table): of the two long sides, the one whose
        # edge band weighs more.
        depth_axis = s.axes[int(np.argmin(s.half))]
        beside = np.array([depth_axis, -depth_axis])
        weight = (_edge_band(beside, slab, rel, p) * dz[:, None]).sum(axis=0)
        return beside[int(np.argmax(weight))].copy()
    if s.rectangularity >= p.min_rectangularity:
        # A straight back stands along one side of a rectangular seat. The sweep's best may
        # lie at a corner (backrest and armrest both in its band): of the two sides beside
        # it, take the one whose edge band weighs more.
        beside = axes[np.argsort(-(axes @ direction))[:2]]
        weight = (_edge_band(beside, slab, rel, p) * dz[:, None]).sum(axis=0)
        return beside[int(np.argmax(weight))].copy()
    # A seat seen in part (a ragged patch) may still have a straight back: its raised points
    # lie along a line, and the seat faces away from it, square to it.
    straight = _straight_back(rel[pts], direction, p)
    if straight is not None:
        return straight
    # Maybe round with a curved back: the opening's opposite, unless the sweep's side
    # rises clearly higher (a backrest seen beside armrests, one of them hidden).
    opening = _opposite_of_opening(rel)
    if _rise(opening, slab, rel, dz, p) + p.back_over_arm >= _rise(direction, slab, rel, dz, p):
        direction, snap = opening, p.snap_round_deg
    if s.framed:  # box-built: its back stands along one of its upright faces, however ragged the seat seen
        snap = 45.0
    close = axes @ direction
    if close.max() > np.cos(np.radians(snap)):
        return axes[int(np.argmax(close))].copy()
    return direction


def _back_spans(direction: np.ndarray, slab: np.ndarray, rel: np.ndarray, dz: np.ndarray,
                 p: SurfaceParams) -> bool:
    """Whether the raised points of a backrest toward ``direction`` (those of ``_edge_band`` in
    the ``backrest_z`` band) span the seat's width: the seat's lateral extent is cut into
    ``back_span_bins`` bins, and at least ``back_min_span`` of them hold such a point. A back
    spans the seat it stands behind; a lamp on a side table, or the end of a bed's headboard
    beside a nightstand, does not."""
    band = _edge_band(direction[None, :], slab, rel, p)[:, 0] & (dz > p.backrest_z[0]) & (dz < p.backrest_z[1])
    perp = np.array([-direction[1], direction[0]])
    lo, hi = np.percentile(slab @ perp, [0.5, 99.5])
    bins = np.floor((rel[band] @ perp - lo) / max(hi - lo, 1e-9) * p.back_span_bins).astype(np.int64)
    held = np.unique(bins[(bins >= 0) & (bins < p.back_span_bins)])
    return len(held) >= p.back_min_span * p.back_span_bins


def _straight_back(back: np.ndarray, direction: np.ndarray, p: SurfaceParams) -> np.ndarray | None:
    """(2,) unit xy normal of a straight backrest (its raised points ``back`` (m, 2) along a line
    at least ``straight_back_length`` long, spread across it less than ``straight_back_ratio`` of
    their length), on the side of ``direction``; None for a curved or short one."""
    if len(back) < 10:
        return None
    c = back - back.mean(axis=0)
    _, sv, vt = np.linalg.svd(c, full_matrices=False)
    loc = c @ vt.T
    length = float(np.percentile(loc[:, 0], 98) - np.percentile(loc[:, 0], 2))
    spread = float(np.percentile(loc[:, 1], 98) - np.percentile(loc[:, 1], 2))
    if length < p.straight_back_length or spread > p.straight_back_ratio * length:
        return None
    normal = np.array([-vt[0, 1], vt[0, 0]])
    return normal if normal @ direction >= 0 else -normal


def _edge_band(dirs: np.ndarray, slab: np.ndarray, rel: np.ndarray, p: SurfaceParams) -> np.ndarray:
    """(m, a) bool: which raised points lie just beyond the seat's edge toward each of ``dirs`` (a, 2).

    The band runs from 5 cm inside the seat's extent toward the direction to ``back_reach``
    beyond it, and no wider than the seat across (plus 2 cm).
    """
    perps = np.column_stack([-dirs[:, 1], dirs[:, 0]])
    edge = np.percentile(slab @ dirs.T, 99.5, axis=0)  # (a,) the seat's extent per direction
    side = np.percentile(np.abs(slab @ perps.T), 99.5, axis=0)  # (a,) its half width across
    along, across = rel @ dirs.T, np.abs(rel @ perps.T)
    return (along >= edge - 0.05) & (along <= edge + p.back_reach) & (across <= side + 0.02)


def _rise(direction: np.ndarray, slab: np.ndarray, rel: np.ndarray, dz: np.ndarray, p: SurfaceParams) -> float:
    """90th percentile height above the seat of the raised points just beyond its edge toward ``direction``."""
    band = _edge_band(direction[None, :], slab, rel, p)[:, 0]
    return float(np.percentile(dz[band], 90)) if np.count_nonzero(band) >= 5 else 0.0


def _opposite_of_opening(rel: np.ndarray, bin_deg: float = 5.0) -> np.ndarray:
    """(2,) unit xy opposite the widest angular gap in raised points around the seat.

    A tub chair's back wraps around; where it is open is the front, and the middle of the
    opening is robust to the back being seen only in part.
    """
    n_bins = int(round(360.0 / bin_deg))
    ang = np.degrees(np.arctan2(rel[:, 1], rel[:, 0])) % 360.0
    occupied = np.bincount((ang // bin_deg).astype(np.int64) % n_bins, minlength=n_bins) >= 2
    if occupied.all() or not occupied.any():
        mean = rel.mean(axis=0)
        return mean / max(np.linalg.norm(mean), 1e-9)
    start = int(np.argmax(occupied))  # walk from an occupied bin so runs do not wrap
    run, best_len, best_mid = 0, 0, 0.0
    for i in range(1, n_bins + 1):
        j = (start + i) % n_bins
        if occupied[j]:
            run = 0
            continue
        run += 1
        if run > best_len:
            best_len, best_mid = run, (start + i - (run - 1) / 2.0) * bin_deg
    front = np.radians(best_mid + bin_deg / 2.0)
    return -np.array([np.cos(front), np.sin(front)])


def _backrest_face(loc: np.ndarray, dz: np.ndarray, l_lo: float, l_hi: float, d_hi: float,
                   p: SurfaceParams) -> float:
    """Depth coordinate of the backrest's front face (its middle part), near ``d_hi``.

    Args:
        loc: (m, 2) raised points in the seat frame (width, depth; depth + toward the back).
        dz: (m,) their heights above the seat.
    """
    mid, half = 0.5 * (l_lo + l_hi), 0.5 * (l_hi - l_lo)
    back = (np.abs(loc[:, 0] - mid) <= 0.8 * half) & (dz > p.backrest_z[0]) & (dz < p.backrest_z[1])
    back &= (loc[:, 1] > d_hi - p.rise_band) & (loc[:, 1] < d_hi + p.back_reach)
    if np.count_nonzero(back) < 5:
        return float(d_hi)
    # The face may lie beyond the seen seat's edge when the seat's rear part was hidden; cushions leaning on
    # the back stand in front of it over part of the width: the face is where most of the width has it.
    faces = _edge_per_bin(loc[back], 10.0, p)
    return float(np.percentile(faces, 75)) if len(faces) else float(np.percentile(loc[back, 1], 10))


def _edge_per_bin(loc: np.ndarray, q: float, p: SurfaceParams) -> np.ndarray:
    """Per ``edge_bin`` metres of width: the ``q``-th percentile depth of the points ``loc`` (m, 2) (width,
    depth) in it, for bins of at least 3 points."""
    b = np.floor(loc[:, 0] / p.edge_bin).astype(np.int64)
    return np.array([np.percentile(loc[b == k, 1], q) for k in np.unique(b) if np.count_nonzero(b == k) >= 3])


def _armrest_faces(lateral: np.ndarray, dz: np.ndarray, l_lo: float, l_hi: float, n_seat: int,
                   p: SurfaceParams) -> tuple[float | None, float | None]:
    """Inner faces (lateral coordinates) of armrests on the low and high sides, None where absent.

    Args:
        lateral: (m,) width coordinates of the raised points beside the place (not the backrest's).
        dz: (m,) their heights above the seat.
        l_lo, l_hi: the seat's lateral extent.
        n_seat: number of seat points (the scan's density scale).
    """
    raised = (dz > p.armrest_z[0]) & (dz < p.armrest_z[1])
    need = max(5, p.armrest_min_fraction * n_seat)
    mid = 0.5 * (l_lo + l_hi)
    # From the seat's edge outward (as far as a missed part of a sofa seat may reach).
    lo_side = raised & (lateral < l_lo + p.rise_band) & (lateral > l_lo - p.arm_search) & (lateral < mid)
    hi_side = raised & (lateral > l_hi - p.rise_band) & (lateral < l_hi + p.arm_search) & (lateral > mid)
    lo = float(np.percentile(lateral[lo_side], 95)) if np.count_nonzero(lo_side) >= need else None
    hi = float(np.percentile(lateral[hi_side], 5)) if np.count_nonzero(hi_side) >= need else None
    return lo, hi


def _clear_above(s: Surface, xy: np.ndarray, width_axis: np.ndarray, width: float, depth: float,
                 occ: Occupancy, p: SurfaceParams, *, core: float | None = None,
                 max_blocked: float | None = None, band: tuple[float, float] | None = None,
                 inset: float = 0.0) -> bool:
    """Whether the central part (``core`` of each side, default ``clear_core``) of the seat has
    free space above it: at most ``max_blocked`` (default ``max_blocked``) of its columns hold
    furniture in the ``band`` above it (default ``clear_above``); ``inset`` (metres) narrows
    the central part (two voxels: occupancy reaches a voxel beyond each query point)."""
    core = p.clear_core if core is None else core
    band = p.clear_above if band is None else band
    max_blocked = p.max_blocked if max_blocked is None else max_blocked
    depth_axis = np.array([-width_axis[1], width_axis[0]])
    step = occ.voxel
    span_w, span_d = max(core * width - inset, step), max(core * depth - inset, step)
    a = np.arange(-0.5, 0.5 + 1e-9, step / max(width, step)) * span_w
    b = np.arange(-0.5, 0.5 + 1e-9, step / max(depth, step)) * span_d
    aa, bb = np.meshgrid(a, b, indexing="ij")
    cols = xy + aa.reshape(-1, 1) * width_axis + bb.reshape(-1, 1) * depth_axis
    # Voxels reach up to one edge above their query point: the last query stays one edge below the band's top.
    zs = s.height + np.arange(band[0], max(band[0], band[1] - step) + 1e-9, step)
    xyz = np.concatenate([np.column_stack([cols, np.full(len(cols), z)]) for z in zs])
    blocked = occ.occupied(xyz).reshape(len(zs), len(cols)).any(axis=0)
    return float(blocked.mean()) <= max_blocked


def _board_above(r: SeatRegion, points: np.ndarray, p: SurfaceParams) -> bool:
    """Whether the object's own points cover the middle of a seat region from above (a shelf board).

    The central ``board_above_core`` of the region (along width and depth) is split into
    ``board_above_cells`` x ``board_above_cells`` cells; a cell is covered when an object point
    lies over it within ``board_above_z`` above the seat.
    """
    depth_axis = np.array([-r.width_axis[1], r.width_axis[0]])
    rel = points[:, :2] - r.center[:2]
    a = (rel @ r.width_axis) / max(r.width * p.board_above_core, 1e-9) + 0.5  # 0..1 across the core
    b = (rel @ depth_axis) / max(r.depth * p.board_above_core, 1e-9) + 0.5
    dz = points[:, 2] - r.center[2]
    sel = (a >= 0) & (a < 1) & (b >= 0) & (b < 1) & (dz >= p.board_above_z[0]) & (dz <= p.board_above_z[1])
    n = p.board_above_cells
    cells = np.unique(np.floor(a[sel] * n).astype(np.int64) * n + np.floor(b[sel] * n).astype(np.int64))
    return len(cells) >= p.board_above_fraction * n * n


def _roofed(r: SeatRegion, occ: Occupancy, p: SurfaceParams) -> bool:
    """Whether the object's own points (``occ``) lie over the seen patch of a seat region, in the
    ``board_above_z`` band: a shelf's board whose seen strip is roofed by the next board while its
    region reaches out in front (``_board_above`` looks at the region's middle). Not other objects':
    chairs pushed under tables and bar stools under a counter's overhang are roofed by another's top
    (and a counter that holds things reads as a shelf).

    The patch's points at least two voxels inside its rectangle's edges (half its side for a narrow
    strip) are tested, so a backrest standing at its rear edge does not count; with fewer than
    ``roof_min_points`` of them, all of its points. A point is roofed where the band holds points
    and the space just above the seat (``clear_above``'s start up to the band) none: a board with
    room under it, not a backrest rising from the seat's edge.
    """
    s = r.surface
    inset = np.minimum(2 * occ.voxel, 0.5 * s.half)
    inner = np.all(np.abs(s.local(s.xy)) <= s.half - inset, axis=1)
    xy = s.xy[inner] if np.count_nonzero(inner) >= p.roof_min_points else s.xy

    def held(lo: float, hi: float) -> np.ndarray:
        zs = s.height + np.arange(lo, hi, occ.voxel)
        xyz = np.column_stack([np.tile(xy, (len(zs), 1)), np.repeat(zs, len(xy))])
        return occ.occupied(xyz).reshape(len(zs), len(xy)).any(axis=0)

    covered = held(*p.board_above_z) & ~held(p.clear_above[0], p.board_above_z[0] - occ.voxel)
    return len(xy) > 0 and float(covered.mean()) > p.roof_fraction


def _boxed_in(r: SeatRegion, points: np.ndarray, p: SurfaceParams) -> bool:
    """Whether a seat region with a backrest is boxed in by the object's own panels: points
    rising ``side_max_rise`` above it behind its middle and at both lateral sides beside its
    front half.
    That is a shelf's or cabinet's lowest board between its side panels, its back panel read as
    a backrest, its upper boards unseen. Armrests stay lower, a wingback's wings stand beside
    the rear half only, and a board between high panels with nothing behind it (a bench
    between two cabinets) is left alone.
    """
    if r.backrest_dir is None:
        return False
    depth_axis = np.array([-r.width_axis[1], r.width_axis[0]])
    rel = points[:, :2] - r.center[:2]
    w, d = rel @ r.width_axis, rel @ depth_axis  # d: + toward the backrest
    high = points[:, 2] - r.center[2] > p.side_max_rise
    beyond = np.abs(w) - 0.5 * r.width
    side = high & (d >= -0.5 * r.depth) & (d <= 0.0) & (beyond >= -0.05) & (beyond <= p.side_reach)
    back = high & (d >= 0.5 * r.depth - 0.05) & (d <= 0.5 * r.depth + p.side_reach) & (np.abs(w) <= 0.3 * r.width)
    return all(np.count_nonzero(m) >= p.side_min_points for m in (side & (w < 0), side & (w > 0), back))


def _clip_to_neighbours(regions: list[SeatRegion], level: float = 0.05) -> list[SeatRegion]:
    """Regions whose width, grown past their seen surface (to armrests), covers another region's
    surface at the same level are cut back to its edge (the straight parts of an L: the second
    part's "armrest" on the corner side is the first part's backrest, across the corner square).
    """
    out = []
    for r in regions:
        depth_axis = np.array([-r.width_axis[1], r.width_axis[0]])
        own = (r.surface.xy - r.center[:2]) @ r.width_axis
        lo, hi = -0.5 * r.width, 0.5 * r.width
        seen_lo, seen_hi = float(np.percentile(own, 0.5)), float(np.percentile(own, 99.5))
        for o in regions:
            if o is r or abs(o.center[2] - r.center[2]) > level:
                continue
            rel = o.surface.xy - r.center[:2]
            w, d = rel @ r.width_axis, rel @ depth_axis
            band = np.abs(d) < 0.5 * r.depth
            if np.count_nonzero(band) < 5:
                continue
            w = w[band]
            beyond_hi, beyond_lo = w[w > seen_hi], w[w < seen_lo]
            if len(beyond_hi) >= 5:
                hi = min(hi, max(seen_hi, float(np.percentile(beyond_hi, 2))))
            if len(beyond_lo) >= 5:
                lo = max(lo, min(seen_lo, float(np.percentile(beyond_lo, 98))))
        if hi < 0.5 * r.width or lo > -0.5 * r.width:
            mid = 0.5 * (lo + hi)
            r = dataclasses.replace(r, width=float(hi - lo),
                                    center=r.center + np.array([mid * r.width_axis[0], mid * r.width_axis[1], 0.0]))
        out.append(r)
    return out


def lower_seats_beside(r: SeatRegion, regions: list[SeatRegion], *, reach: float = 0.35,
                       max_rise: float = np.inf, backed_only: bool = False) -> list[SeatRegion]:
    """The regions of ``regions`` that region ``r`` sits well above (0.08 to ``max_rise`` metres) close
    beside: within ``reach`` metres of their rectangle (an arm's width and a table's edge) or overlapping
    it. ``r`` is then an armrest's top, or a side table's top against a sofa's arm: a seat does not end
    in a higher seat. ``backed_only``: only seats with a backrest count as the lower one."""
    return [o for o in regions
            if o is not r and 0.08 < r.center[2] - o.center[2] < max_rise
            and (o.backrest_dir is not None or not backed_only)
            and (np.linalg.norm(r.center[:2] - o.center[:2]) < 0.5 * (o.width + r.width) + 0.1
                 or _rect_gap(r, o) < reach)]


def _drop_armrest_tops(regions: list[SeatRegion]) -> list[SeatRegion]:
    """The regions of one object less those beside a lower one (``lower_seats_beside``)."""
    return [r for r in regions if not lower_seats_beside(r, regions)]


def _rect_gap(r: SeatRegion, o: SeatRegion) -> float:
    """Plan distance (metres) from the edge of region ``r`` (a disc of its half size) to region ``o``'s rectangle."""
    depth_axis = np.array([-o.width_axis[1], o.width_axis[0]])
    rel = r.center[:2] - o.center[:2]
    loc = np.array([rel @ o.width_axis, rel @ depth_axis])
    out = np.clip(np.abs(loc) - 0.5 * np.array([o.width, o.depth]), 0.0, None)
    return float(np.linalg.norm(out) - 0.5 * min(r.width, r.depth))


def _object_kind(points: np.ndarray, surfaces: list[Surface], regions: list[SeatRegion],
                 p: SurfaceParams) -> str:
    """Kind of the object; sets each seat region's kind as a side effect."""
    top = float(points[:, 2].max()) if len(points) else 0.0
    levels = sorted(s.height for s in surfaces if s.area * s.fill >= p.shelf_board_area)
    boards = [h for i, h in enumerate(levels) if i == 0 or h - levels[i - 1] >= p.shelf_board_gap]
    if top > p.shelf_height and len(boards) >= p.shelf_boards:
        return "shelf"
    if not any(top - r.center[2] <= p.max_rise_above_seat for r in regions) and top > p.shelf_height:
        return "shelf"
    big_high = [s for s in surfaces if s.height > p.table_z and s.area * s.fill >= p.table_min_area
                and 2 * s.half.min() >= p.table_min_side]
    # Nothing one sits on rises this far above its seat: a board of a shelf or cabinet.
    regions[:] = [r for r in regions if top - r.center[2] <= p.max_rise_above_seat]
    # A long seat with a back but shallower than any sofa's is a shelf's board before its back panel.
    regions[:] = [r for r in regions if r.backrest_dir is None or n_places(r.width) < 2
                  or r.depth >= p.sofa_min_depth or r.confidence <= p.partial_confidence]
    for r in regions:
        if r.backrest_dir is not None:
            r.kind = "sofa" if n_places(r.width) >= 2 else "chair"
        elif r.depth > p.low_table_depth and r.width > p.low_table_width:
            r.kind = "table"
        else:
            r.kind = "bench" if r.width >= 0.8 else "stool"
    regions[:] = [r for r in regions if r.kind != "table"]
    if regions:
        main = max(regions, key=lambda r: r.width * r.depth)
        if main.backrest_dir is None and big_high and max(s.area for s in big_high) > main.width * main.depth:
            return "table"  # a large top above a small backless "seat": a table's lower board
        return main.kind
    return "table" if big_high else "other"
