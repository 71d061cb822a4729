"""Split an instance made of touching objects: over-segment into surfaces, then grow and merge.

Connected components of an occupancy grid keep apart only what air separates; real rooms
have chairs pushed under tables, side tables against sofas, sofas in corners beside
curtains and radiators, stools at counters. Such an instance is over-segmented on its
voxel grid (``voxel`` metres) and the pieces are grown and merged again:

1. *Seeds*: connected groups of "flat" voxels (most of their points have up-facing normals)
   of at least ``min_seed_area``: seat boards, cushions, table tops, shelf boards, the tops
   of backs and armrests. A chair-height seed that is two chairs' seats meeting through a neck
   (two chairs pushed under a table's corner, seats touching corner to corner) is cut there
   (``_split_necks``); a sofa's cushions, which meet along their depth, are not.
2. *Merge seeds* that belong to one object: boards stacked over the same footprint
   (similar areas, overlapping by ``stack_iou``: a shelf, a table's lower board); boards just
   under or over such a stack, within its footprint, whatever their seen area (the boards of a
   shelf hide each other, so the lower ones show as strips; a board over it is at most twice
   as long as the stack, so a counter's overhang over a bar stool's seat and footrest is no
   more of the stool's boards); and narrow tops (at most
   ``narrow_top`` thick: a back's or an armrest's top, straight or curved; or up to
   ``long_top[0]`` thick and ``long_top[1]`` times as long: a long back with a cushion lying
   on it) that stand beside
   and above a seat-height seed, within ``beside_gap``, and not on another surface above it
   (a sill or a shelf behind a sofa's back).
3. *Grow*: parts hang beneath the surface they belong to. Each merged seed first grows
   alone through the voxels under its own footprint (its cells grown by one), and a voxel
   under several footprints joins the nearest of them along the voxel graph (geodesic
   distance, 26-neighbourhood): legs, aprons and cabinet fronts go with the top over them,
   even where a touching neighbour's seat is nearer (a bar stool in front of a counter's
   cabinets). Under its footprint a voxel also hangs from the seed right above it across a
   short unseen gap of its column (the shadow under a counter's overhang hides where the
   cabinet front meets the top). The voxels under no footprint (backrests behind their seat, armrests) then join
   the seed nearest along the whole graph, so a touching neighbour is cut where the growths meet.
4. A seat-height object keeps nothing higher than ``max_rise`` above its seed (a curtain or
   a wall remnant above a sofa's back); those voxels join another neighbouring object or
   stand alone (never the object they were cut from); objects of fewer than
   ``min_object_points`` points join the nearest object.

Only an instance with two or more merged seeds is split; others are left whole.

Failure cases: a part under a neighbour's surface and nearer to it than to its own goes to
the neighbour (a chair's legs far under a table top, when the chair's seat was not seen); a
part under no surface and nearer (along the grid) to a neighbour's surface than to its own
goes to the neighbour (the top of a chair's back that leans on a table's edge); a seat seen
only from below or entirely hidden gives no seed, so its legs and back join the neighbour
they touch (the partial-seat search in ``surfaces.py`` still looks at them); two seats at
the same height that touch edge to edge (a chair against a sofa's end) make one seed and one
object (the seat surfaces are then split into straight parts); a shelf whose boards were
each seen in a different part (no two of similar area over each other) is not recognised as
a stack and may be cut between its boards, its lowest board then read as a seat; a bar stool
whose seat touches a counter's overhang along a wide edge can stay with the counter; an
object seen sparsely (far from the scan path) has its seat in scattered flat voxels, no
seed of the minimum area, and may be cut into pieces (a sofa read as chairs); a long narrow
top behind a seat and higher (a console table behind a sofa) joins the seat as its back's top.

Everything is in the world frame (metres, +Z up, floor z = 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

_OFFSETS = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1)
                     if (i, j, k) > (0, 0, 0)], dtype=np.int64)  # 13: each neighbour pair once


@dataclass(frozen=True)
class SplitParams:
    """Thresholds of the touching-object split (lengths in metres)."""

    voxel: float = 0.04  # grid edge (at least the clustering voxel)
    flat_cos: float = 0.9  # a point is flat when |normal z| exceeds this (about 25 deg)
    flat_share: float = 0.5  # a voxel is flat when this share of its points is
    min_seed_area: float = 0.03  # square metres: a smaller flat group is not a seed ...
    min_seed_z: float = 0.1  # ... nor one lower than this (a pedestal's base plate)
    same_level: float = 0.03  # seeds at most this far apart in height and one cell apart are one surface
    stack_iou: float = 0.5  # seeds one above the other, of similar areas (this ratio), overlapping by this share, are one object
    stack_below_gap: float = 0.45  # a seed at most this far under (over) the lowest (highest) board of a stack ...
    stack_below_cover: float = 0.8  # ... with this share of its (that board's) cells covered joins the stack
    stack_over_length: float = 0.5  # a board over a stack is at most 1 / this as long as the stack (a counter over a stool is not)
    narrow_top: float = 0.3  # a seed at most this wide (short side) is a back's or an arm's top ...
    long_top: tuple[float, float] = (0.45, 3.0)  # ... or one this wide at most and this many times as long (a cushion leaning on a long back) ...
    beside_gap: float = 0.3  # ... when it stands this close beside a seat-height seed ...
    top_rise: tuple[float, float] = (0.08, 0.7)  # ... and this much higher (with all seeds stacked on it)
    arm_rise: float = 0.3  # a smaller seat-height seed this much higher than one ...
    arm_gap: float = 0.12  # ... this close beside it is a broad armrest's top ...
    arm_max_width: float = 0.35  # ... at most this wide (short side; a side table's top is wider)
    seat_band: tuple[float, float] = (0.25, 0.9)  # heights of seat-height seeds
    neck: float = 0.12  # a chair-height seed whose parts (each a chair's seat) meet through less is two ...
    neck_part: tuple[float, float] = (0.3, 0.65)  # ... a chair's seat: between these squares ...
    neck_max_z: float = 0.6  # ... at most this high (not a table's top) ...
    neck_contact: float = 0.2  # ... that border each other along less than this (a sofa's cushions meet along their depth)
    max_rise: float = 0.85  # a seat-height object keeps nothing higher above its seed (below surfaces.max_rise_above_seat)
    min_object_points: int = 80  # a smaller object joins its neighbour


def split_instance(points: np.ndarray, normals: np.ndarray, p: SplitParams = SplitParams()) -> np.ndarray:
    """Object label per point of one instance: 0..k-1 (k = 1 when nothing needs splitting).

    Args:
        points: (n, 3) float64, world frame, metres: the instance's points.
        normals: (n, 3) float64, unit (sign ignored; zero rows count as not flat).
        p: thresholds.

    Returns:
        (n,) int64 object labels, numbered by their first point.
    """
    n = len(points)
    if n < 2 * p.min_object_points:
        return np.zeros(n, dtype=np.int64)
    origin = points.min(axis=0)
    keys = np.floor((points - origin) / p.voxel).astype(np.int64)
    shape = keys.max(axis=0) + 1
    lin = np.ravel_multi_index(keys.T, shape)
    vox, inverse = np.unique(lin, return_inverse=True)
    flat_pt = np.abs(normals[:, 2]) > p.flat_cos
    share = np.bincount(inverse, weights=flat_pt, minlength=len(vox)) / np.bincount(inverse, minlength=len(vox))
    ijk = np.column_stack(np.unravel_index(vox, shape))
    grid_flat = np.zeros(shape, dtype=bool)
    grid_flat[tuple(ijk[share >= p.flat_share].T)] = True
    seeds, n_seeds = ndimage.label(grid_flat, structure=np.ones((3, 3, 3)))
    vox_seed = seeds[tuple(ijk.T)]
    vox_seed, apart = _split_necks(vox_seed, ijk, points[:, 2], inverse, n_seeds, p)
    n_seeds = int(vox_seed.max())
    area = np.bincount(vox_seed, minlength=n_seeds + 1) * p.voxel ** 2
    big = np.flatnonzero(area >= p.min_seed_area)
    big = big[big > 0]
    if len(big) < 2:
        return np.zeros(n, dtype=np.int64)
    z_of = {int(s): float(np.median(points[vox_seed[inverse] == s, 2])) for s in big}
    big = [s for s in big if z_of[int(s)] >= p.min_seed_z]  # base plates and floor remnants are no surfaces
    if len(big) < 2:
        return np.zeros(n, dtype=np.int64)
    xy_of = {int(s): ijk[vox_seed == s, :2] for s in big}
    group = _merge_seeds([int(s) for s in big], z_of, xy_of, p, apart)
    if len(set(group.values())) < 2:
        return np.zeros(n, dtype=np.int64)
    source_group = np.full(len(vox), -1, dtype=np.int64)
    for s, g in group.items():
        source_group[vox_seed == s] = g
    vox_obj = _grow(ijk, shape, source_group)
    # Seat-height objects keep nothing far above their surface (curtains, wall remnants).
    group_z = {g: min(z_of[s] for s in group if group[s] == g) for g in set(group.values())}
    vz = origin[2] + (ijk[:, 2] + 0.5) * p.voxel
    next_obj = max(group.values()) + 1
    group_top = {g: max(z_of[s] for s in group if group[s] == g) for g in set(group.values())}
    cut_from: dict[int, int] = {}  # label of a part cut off a seat-height object -> that object
    for g, z in group_z.items():
        if p.seat_band[0] <= z <= p.seat_band[1] and group_top[g] - z <= p.top_rise[1]:  # not a shelf's stack
            high = (vox_obj == g) & (vz > z + p.max_rise)
            if np.any(high):
                vox_obj[high] = next_obj
                cut_from[next_obj] = g
                next_obj += 1
    labels = vox_obj[inverse]
    labels = _absorb_small(points, labels, p, cut_from)
    _, first, inv = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return order[inv].astype(np.int64)


def _split_necks(vox_seed: np.ndarray, ijk: np.ndarray, z: np.ndarray, inverse: np.ndarray, n_seeds: int,
                 p: SplitParams) -> tuple[np.ndarray, set[frozenset[int]]]:
    """Seed per voxel, with each seat-height seed that is two seats meeting through a neck (two chairs
    pushed under a table's corner, their seats touching corner to corner) cut in two or more; and the
    pairs of seeds so cut apart (``_merge_seeds`` does not join them again as one surface).

    A seed at most ``neck_max_z`` high has its footprint (its voxels' columns, holes filled) opened by a square ``neck``
    wide, which loses what joins its parts through less than that; when two or more parts are left, each
    of them between the ``neck_part`` squares, each of the seed's voxels goes to its nearest part (new
    seed numbers after ``n_seeds``), unless two of the parts then border each other along more than
    ``neck_contact`` (the cushions of a sofa, seen apart at their seams).
    """
    out, apart, next_seed = vox_seed.copy(), set(), n_seeds + 1
    size = int(np.ceil(p.neck / p.voxel))
    part_cells = (p.neck_part[0] / p.voxel) ** 2
    vox_z = np.bincount(inverse, weights=z, minlength=len(vox_seed)) / np.bincount(inverse, minlength=len(vox_seed))
    counts = np.bincount(vox_seed, minlength=n_seeds + 1)
    for s in np.flatnonzero(counts >= 2 * part_cells):
        if s == 0:
            continue
        mine = np.flatnonzero(vox_seed == s)
        if not p.seat_band[0] <= float(np.median(vox_z[mine])) <= p.neck_max_z:
            continue
        xy = ijk[mine, :2] - ijk[mine, :2].min(axis=0) + size
        img = np.zeros(xy.max(axis=0) + size + 1, dtype=bool)
        img[xy[:, 0], xy[:, 1]] = True
        # Holes first: a seat seen sparsely is full of them, and the opening would eat it away with the neck.
        opened, n = ndimage.label(ndimage.binary_opening(ndimage.binary_fill_holes(img), structure=np.ones((size, size))))
        area = np.bincount(opened.ravel(), minlength=n + 1)
        big = [m for m in range(1, n + 1) if area[m] >= part_cells]
        if len(big) < 2 or area[big].max() > (p.neck_part[1] / p.voxel) ** 2:
            continue
        _, idx = ndimage.distance_transform_edt(~np.isin(opened, big), return_indices=True)
        part_img = np.zeros(img.shape, dtype=np.int64)
        part_img[xy[:, 0], xy[:, 1]] = opened[idx[0], idx[1]][xy[:, 0], xy[:, 1]]
        if _longest_border(part_img) * p.voxel > p.neck_contact:
            continue
        nearest = part_img[xy[:, 0], xy[:, 1]]
        parts = [int(s)]
        for m in big[1:]:
            parts.append(next_seed)
            out[mine[nearest == m]] = next_seed
            next_seed += 1
        apart |= {frozenset((a, b)) for a in parts for b in parts if a < b}
    return out, apart


def _longest_border(part_img: np.ndarray, reach: int = 2) -> int:
    """Cells along the longest border between two parts of a labelled image (0: background): over each
    pair, the longer side of the box round the cells of one part within ``reach`` cells of the other (a
    seam between two cushions is a border along its whole length, though few of its cells were seen)."""
    best = 0
    labels = [k for k in np.unique(part_img) if k > 0]
    for a in labels:
        near = ndimage.binary_dilation(part_img == a, structure=np.ones((2 * reach + 1, 2 * reach + 1)))
        for b in labels:
            ij = np.argwhere(near & (part_img == b))
            if b != a and len(ij):
                best = max(best, int((ij.max(axis=0) - ij.min(axis=0)).max()) + 1)
    return best


def _merge_seeds(seeds: list[int], z_of: dict[int, float], xy_of: dict[int, np.ndarray],
                 p: SplitParams, apart: set[frozenset[int]] = frozenset()) -> dict[int, int]:
    """Seed -> group: stacked boards and narrow tops beside a seat join one group (seeds cut ``apart``
    at a neck are not one surface seen in pieces)."""
    parent = {s: s for s in seeds}

    def find(s: int) -> int:
        while parent[s] != s:
            s = parent[s]
        return s

    cells = {s: set(map(tuple, xy_of[s])) for s in seeds}
    ring = [(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)]
    grown = {s: {(a + i, b + j) for a, b in cells[s] for i, j in ring} for s in seeds}
    for a in seeds:
        for b in seeds:
            if a >= b:
                continue
            inter = len(cells[a] & grown[b])
            small, large = sorted((len(cells[a]), len(cells[b])))
            if inter >= p.stack_iou * small and small >= p.stack_iou * large and abs(z_of[a] - z_of[b]) > 0.1:
                parent[find(b)] = find(a)
    width = {s: min(_sides(xy_of[s])[0], _thickness(xy_of[s])) * p.voxel for s in seeds}
    for a in seeds:  # one surface seen in pieces (a gap of non-flat voxels across a table top)
        for b in seeds:
            if a < b and abs(z_of[a] - z_of[b]) <= p.same_level and _gap(xy_of[a], xy_of[b]) <= 1.0 \
                    and frozenset((a, b)) not in apart:
                parent[find(b)] = find(a)
    _join_boards_of_stacks(seeds, z_of, cells, grown, parent, find, p)
    stacked_top = {}
    for s in seeds:
        stacked_top[find(s)] = max(stacked_top.get(find(s), -np.inf), z_of[s])
    # A smaller seat-height seed a little higher than one beside it is an armrest's top (broad arms).
    for arm in sorted(seeds, key=lambda v: -z_of[v]):
        for seat in seeds:
            rise = z_of[arm] - z_of[seat]
            if seat == arm or not p.seat_band[0] <= z_of[seat] <= p.seat_band[1] or len(cells[arm]) > len(cells[seat]):
                continue
            if z_of[arm] > p.seat_band[1] or width[seat] <= p.narrow_top:
                continue  # an arm's top is at seat height too, beside a seat (not beside a back's top)
            if stacked_top[find(arm)] - z_of[seat] > p.top_rise[1]:
                continue  # a stack of boards (a shelf) beside the seat
            if width[arm] > p.arm_max_width:
                continue  # a side table's top against the arm, not the arm's own top
            if p.top_rise[0] <= rise <= p.arm_rise and _gap(xy_of[arm], xy_of[seat]) * p.voxel <= p.arm_gap:
                parent[find(arm)] = find(seat)
                break
    length = {s: _sides(xy_of[s])[1] * p.voxel for s in seeds}
    for top in seeds:
        narrow = width[top] <= p.narrow_top or (width[top] <= p.long_top[0] and length[top] >= p.long_top[1] * width[top])
        if not narrow or find(top) != top or stacked_top.get(top, -np.inf) > z_of[top] + p.same_level:
            continue
        best, best_rise = None, -np.inf
        for seat in seeds:
            rise = z_of[top] - z_of[seat]
            if seat == top or not p.seat_band[0] <= z_of[seat] <= p.seat_band[1] or width[seat] <= p.narrow_top:
                continue
            if stacked_top[top] - z_of[seat] > p.top_rise[1]:
                continue  # the top of a stack of boards (a shelf), not of a back or an arm
            if not p.top_rise[0] <= rise <= p.top_rise[1]:
                continue
            if any(z_of[seat] < z_of[o] < z_of[top] - p.top_rise[0] and len(cells[top] & grown[o]) >= 0.5 * len(cells[top])
                   for o in seeds if o not in (seat, top)):
                continue  # it stands on another surface above the seat (a sill or a shelf over a sofa's back)
            gap = _gap(xy_of[top], xy_of[seat]) * p.voxel
            if gap <= p.beside_gap and rise > best_rise:  # a back's top rather than a table's edge
                best, best_rise = seat, rise
        if best is not None:
            parent[find(top)] = find(best)
    roots = sorted({find(s) for s in seeds})
    return {s: roots.index(find(s)) for s in seeds}


def _join_boards_of_stacks(seeds: list[int], z_of: dict[int, float], cells: dict, grown: dict,
                           parent: dict[int, int], find, p: SplitParams) -> None:
    """Seeds just under or over a stack of boards (two or more stacked boards: a shelf), within
    its footprint, are more of its boards, however little of them was seen.

    The boards of a shelf hide each other from a scanner (from above, the lower ones show as
    strips; from the side, the top one shows whole and the rest as strips), so their areas
    differ too much for the similar-area rule. A seed joins a stack when it lies within
    ``stack_below_gap`` under the stack's lowest board with ``stack_below_cover`` of its cells
    under it, or over its highest board covering that much of it. A seat under a table top
    is not under a stack. Updates ``parent`` in place until nothing changes.
    """
    changed = True
    while changed:
        changed = False
        stacks: dict[int, list[int]] = {}
        for s in seeds:
            stacks.setdefault(find(s), []).append(s)
        for root, members in sorted(stacks.items()):
            if len(members) < 2:
                continue
            low = min(members, key=lambda v: z_of[v])
            high = max(members, key=lambda v: z_of[v])
            for x in sorted(seeds, key=lambda v: -z_of[v]):
                if find(x) == find(root):
                    continue
                under = 0.1 < z_of[low] - z_of[x] <= p.stack_below_gap and \
                    len(cells[x] & grown[low]) >= p.stack_below_cover * len(cells[x])
                over = 0.1 < z_of[x] - z_of[high] <= p.stack_below_gap and \
                    len(cells[high] & grown[x]) >= p.stack_below_cover * len(cells[high]) and \
                    _sides(np.array(sorted(set().union(*(cells[m] for m in members)))))[1] >= \
                    p.stack_over_length * _sides(np.array(sorted(cells[x])))[1]
                if under or over:
                    parent[find(x)] = find(root)
                    changed = True
                    break
            if changed:
                break


def _sides(ij: np.ndarray) -> tuple[float, float]:
    """(short, long) sides (in cells) of the principal-axis bounding box of 2-D cells (2nd-98th percentile)."""
    if len(ij) < 3:
        return 1.0, 1.0
    c = ij - ij.mean(axis=0)
    _, _, vt = np.linalg.svd(c.astype(np.float64), full_matrices=False)
    loc = c @ vt.T
    extent = np.percentile(loc, 98, axis=0) - np.percentile(loc, 2, axis=0)
    return float(np.min(extent) + 1.0), float(np.max(extent) + 1.0)


def _thickness(ij: np.ndarray) -> float:
    """Thickness (in cells) of 2-D cells: twice the largest inscribed radius, so that a
    curved strip (a barrel chair's back top) is as narrow as it is thick, not as its box."""
    lo = ij.min(axis=0)
    img = np.zeros(ij.max(axis=0) - lo + 3, dtype=bool)
    img[ij[:, 0] - lo[0] + 1, ij[:, 1] - lo[1] + 1] = True
    img = ndimage.binary_fill_holes(ndimage.binary_closing(np.pad(img, 1), np.ones((3, 3)))[1:-1, 1:-1] | img)
    return float(2.0 * ndimage.distance_transform_edt(img).max() - 1.0)


def _gap(a: np.ndarray, b: np.ndarray) -> float:
    """Smallest distance (cells) between two sets of 2-D cells."""
    from scipy.spatial import cKDTree

    d, _ = cKDTree(b).query(a, k=1)
    return float(max(d.min() - 1.0, 0.0))


def _grow(ijk: np.ndarray, shape, source_group: np.ndarray, margin: int = 1, hang_voxels: int = 3) -> np.ndarray:
    """(v,) int64: the group each voxel joins, along the 26-neighbour voxel graph.

    Parts hang beneath the surface they belong to: first each group grows alone through
    the voxels under its own footprint (its seeds' cells, grown by ``margin`` cells), and a
    voxel under several footprints joins the nearest of those groups (geodesic distance); so
    a cabinet front under a counter top stays with the counter even where a bar stool's
    seat, beside it, is nearer. Voxels under no footprint reached this way then join the
    group nearest along the whole graph, counting the distance already travelled. In the first
    step a voxel also hangs from its group's seed right above it, across up to ``hang_voxels``
    empty voxels of its column (a link as long as the gap): the shadow under a counter's
    overhang cuts the cabinet front off the top in the scan, not the stool pushed under it.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    lin = np.ravel_multi_index(ijk.T, shape)
    rows, cols, weights = [], [], []
    for off in _OFFSETS:
        nb = ijk + off
        ok = np.all((nb >= 0) & (nb < shape), axis=1)
        nb_lin = np.ravel_multi_index(nb[ok].T, shape)
        pos = np.searchsorted(lin, nb_lin)
        pos = np.minimum(pos, len(lin) - 1)
        hit = lin[pos] == nb_lin
        src = np.flatnonzero(ok)[hit]
        rows.append(src)
        cols.append(pos[hit])
        weights.append(np.full(len(src), float(np.linalg.norm(off))))
    rows, cols, weights = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    n = len(lin)
    # Column neighbours across a short unseen gap: (lower voxel, the next occupied one above, gap).
    order = np.argsort(lin)  # by (i, j), then height
    gap = ijk[order[1:], 2] - ijk[order[:-1], 2]
    hang = np.all(ijk[order[1:], :2] == ijk[order[:-1], :2], axis=1) & (gap > 1) & (gap <= hang_voxels + 1)
    low, high, gap = order[:-1][hang], order[1:][hang], gap[hang].astype(float)
    groups = [int(g) for g in np.unique(source_group[source_group >= 0])]
    dist = np.full((len(groups), n), np.inf)
    for k, g in enumerate(groups):
        src = source_group == g
        foot = np.zeros(shape[:2], dtype=bool)
        foot[ijk[src, 0], ijk[src, 1]] = True
        foot = ndimage.binary_dilation(foot, structure=np.ones((3, 3)), iterations=margin) if margin else foot
        allowed = foot[ijk[:, 0], ijk[:, 1]]
        keep = allowed[rows] & allowed[cols]
        hangs = (source_group[high] == g) & allowed[low]  # hangs right under the group's own seed
        graph = coo_matrix((np.concatenate([weights[keep], gap[hangs]]),
                            (np.concatenate([rows[keep], low[hangs]]), np.concatenate([cols[keep], high[hangs]]))),
                           shape=(n, n)).tocsr()
        dist[k] = dijkstra(graph, directed=False, indices=np.flatnonzero(src), min_only=True)
    out = np.full(n, -1, dtype=np.int64)
    best = np.argmin(dist, axis=0)
    claimed = np.isfinite(dist[best, np.arange(n)])
    out[claimed] = np.array(groups)[best[claimed]]
    if np.all(claimed):
        return out
    # The rest: nearest along the whole graph from the claimed voxels (one virtual source per group).
    c_idx = np.flatnonzero(claimed)
    virt = n + best[c_idx]
    graph = coo_matrix((np.concatenate([weights, dist[best[c_idx], c_idx] + 1e-9]),
                        (np.concatenate([rows, virt]), np.concatenate([cols, c_idx]))),
                       shape=(n + len(groups), n + len(groups))).tocsr()
    d2, _, nearest = dijkstra(graph, directed=False, indices=n + np.arange(len(groups)), min_only=True,
                              return_predecessors=True)
    rest = ~claimed & np.isfinite(d2[:n])
    out[rest] = np.array(groups)[nearest[:n][rest] - n]
    return out


def _absorb_small(points: np.ndarray, labels: np.ndarray, p: SplitParams,
                  cut_from: dict[int, int] | None = None) -> np.ndarray:
    """Objects with fewer than ``min_object_points`` points (and points of none, -1) join the nearest object.

    A small part cut off a seat-height object (``cut_from``: its label -> that object's)
    never goes back to it: it joins the nearest other object, or stays alone.
    """
    from scipy.spatial import cKDTree

    cut_from = cut_from or {}
    out = labels.copy()
    counts = np.bincount(out[out >= 0], minlength=1)
    big = np.flatnonzero(counts >= p.min_object_points)
    if len(big) == 0:
        return np.zeros_like(out)
    small = ~np.isin(out, big)  # unreached points (-1) too
    for cut, source in cut_from.items():
        mine = out == cut
        if not np.any(mine) or counts[cut] >= p.min_object_points:
            continue
        others = np.flatnonzero(~small & (out != source))
        small[mine] = False  # stays alone unless another object is near
        if len(others):
            dist, near = cKDTree(points[others]).query(points[mine], k=1)
            if np.median(dist) <= 2 * p.voxel:
                out[mine] = np.bincount(out[others[near]]).argmax()
    if np.any(small):
        keep = np.flatnonzero(~small)
        _, near = cKDTree(points[keep]).query(points[small], k=1)
        out[small] = out[keep[near]]
    return out
