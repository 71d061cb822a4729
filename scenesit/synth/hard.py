"""Hard generated rooms (``generate_room(seed, realism="hard")``): furnished the way people furnish.

Unlike the easy rooms (``scenesit.synth.rooms``: a rectangle, pieces 0.1 m apart), a hard
room is a floor plan (``scenesit.synth.plans``: L-shaped rooms, flats of 2-3 rooms with
doorways) furnished in groups that touch walls and each other:

- living room: a sofa in a corner (back and one arm against walls) or an L-shaped sectional
  in a corner, a side table against a free arm, cushions and books on the seats; maybe an
  armchair against a wall, a TV on a low cabinet (a seat-high top that is no seat), a shelf,
  a dining table.
- kitchen: a counter along a wall with things on it, and a breakfast bar (counter with an
  overhang) with 2-4 bar stools pushed partly under it, facing it; or a dining table.
- bedroom: a bed against a wall (often in a corner) with nightstands against it, a desk
  against a wall with its chair pushed under, maybe an armchair.
- dining tables: chairs along the long sides (and ends), most pushed in so the seat is partly
  under the table top (tag ``under_table``), some pulled out; sometimes a backless bench
  along one side instead, facing the table (its ``forward``: toward the table).

"Touching" means ``HardParams.touch_m`` apart (2 mm: closer than any scan resolves), so
pieces never intersect each other or the walls, which the tests check with exact booleans.
Every seat keeps a free strip in front of it (or, for tucked chairs and bar stools, behind
it) joined to the free floor of the whole flat, so a person can reach it; doorways stay
clear. Seat conventions: ``scenesit.synth.furniture`` and ``scenesit.synth.household``;
tags: ``scenesit.schema.Seat``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from scenesit.conventions import yaw_rotation
from scenesit.schema import Seat
from scenesit.synth import household as hh
from scenesit.synth.furniture import FurniturePiece, make_chair, make_piece
from scenesit.synth.floorgrid import reachable
from scenesit.synth.plans import FloorPlan, Rect, draw_plan


@dataclass(frozen=True)
class HardParams:
    """How hard rooms are laid out."""

    wall_height_range: tuple[float, float] = (2.4, 2.8)  # metres
    wall_thickness: float = 0.1  # metres
    touch_m: float = 0.002  # gap of pieces that touch (a wall, each other), metres
    approach_m: float = 0.6  # free strip in front of (or behind) each seat, metres
    door_clear_m: float = 0.8  # free floor either side of a doorway, metres
    body_radius_m: float = 0.2  # a person's radius for reachability, metres
    grid_m: float = 0.05  # reachability grid cell, metres
    tries_per_group: int = 40


@dataclass
class _Group:
    """Pieces placed as a unit, in a local frame (back to a wall on -X) or, once placed, the world.

    Attributes:
        pieces: furniture (and its clutter), local or world frame.
        zones: (k, 2, 2) [[xmin, ymin], [xmax, ymax]] areas that must stay free (approaches).
        snap: (2,) local direction of the end of the wall the group pushes into (a corner), or None.
        wall: whether its back goes against a wall.
    """

    pieces: list[FurniturePiece]
    zones: list[np.ndarray]
    snap: np.ndarray | None = None
    wall: bool = True

    def bounds(self) -> np.ndarray:
        """(2, 2) xy bounds of all pieces."""
        b = np.array([p.footprint for p in self.pieces])
        return np.array([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])

    def moved(self, xy, yaw: float) -> "_Group":
        rot = yaw_rotation(yaw)[:2, :2]
        zones = []
        for z in self.zones:
            c = np.array([[z[0, 0], z[0, 1]], [z[1, 0], z[0, 1]], [z[1, 0], z[1, 1]], [z[0, 0], z[1, 1]]]) @ rot.T + xy
            zones.append(np.array([c.min(axis=0), c.max(axis=0)]))
        snap = None if self.snap is None else rot @ self.snap
        return _Group([p.moved(xy, yaw) for p in self.pieces], zones, snap, self.wall)


def generate_hard_room(seed: int, params: HardParams = HardParams(), *, plan_style: str | None = None):
    """A hard room for a seed (see the module docstring); ``generate_room(seed, realism="hard")``.

    Args:
        seed: random seed, >= 0.
        params: layout parameters.
        plan_style: one of ``plans.PLAN_STYLES``; default drawn.

    Returns:
        ``rooms.Room`` with ``realism="hard"`` and its ``plan``; seating pieces first.
    """
    from scenesit.synth.rooms import _FLOOR_COLORS, _WALL_COLORS, Room

    rng = np.random.default_rng([int(seed), 7])  # a stream of its own: easy rooms stay as they were
    plan = draw_plan(rng, plan_style, wall_thickness=params.wall_thickness)
    height = float(rng.uniform(*params.wall_height_range))
    placed: list[_Group] = []
    cache: dict = {}  # id(piece) -> (piece, the grid cells it stands over)
    keep_free = [np.array([d.lo, d.hi]) + np.array([[-1.0], [1.0]]) * params.door_clear_m for d in plan.doors]
    for room in plan.rooms:
        for options in _menu(rng, room, plan):
            for build in options:  # the first alternative that finds a place
                group = _place(rng, build, room, plan, placed, keep_free, params, cache)
                if group is not None:
                    placed.append(group)
                    break
    pieces = _finish(rng, [p for g in placed for p in g.pieces], plan, params)
    size = plan.bounds[1] - plan.bounds[0]
    floor, wall = (np.array(c[int(rng.integers(len(c)))], np.uint8) for c in (_FLOOR_COLORS, _WALL_COLORS))
    return Room(seed=int(seed), size=size, pieces=pieces, structure=plan.structure(height), wall_height=height,
                floor_color=floor, wall_color=wall, realism="hard", plan=plan)


# --- what goes in each room ---------------------------------------------------------------

def _menu(rng: np.random.Generator, room: Rect, plan: FloorPlan) -> list[tuple[Callable[[np.random.Generator], _Group], ...]]:
    """Group builders for one room, most important first; each entry lists alternatives in order."""
    area = float(np.prod(room.size))
    if room.name == "kitchen":
        menu = [(_bar, _dining), (_wall_counter,)] if rng.random() < 0.75 else [(_dining, _bar), (_wall_counter,)]
        if area > 14 and rng.random() < 0.4:
            menu.append((_dining,))
    elif room.name == "bedroom":
        menu = [(_bed,), (_desk,)] if rng.random() < 0.7 else [(_bed,)]
        if rng.random() < 0.3:
            menu.append((_armchair,))
        menu.append((_shelf,))
    else:
        sofas = (_sectional, _corner_sofa, _wall_sofa) if rng.random() < 0.4 else (_corner_sofa, _wall_sofa)
        menu = [sofas]
        if rng.random() < 0.6:
            menu.append((_armchair,))
        if rng.random() < 0.5:
            menu.append((_tv_stand,))
        if plan.style in ("single", "two_rooms") and rng.random() < 0.6 or area > 20:
            menu.append((_bar, _dining) if plan.style == "single" and rng.random() < 0.5 else (_dining,))
        menu.append((_shelf,))
    return menu


def _front_zone(seats: list[Seat], depth: float, *, behind: bool = False) -> list[np.ndarray]:
    """Axis-aligned (2, 2) free zones ``depth`` deep in front of (or behind) each seat, local frame."""
    zones = []
    for s in seats:
        f = -s.forward[:2] if behind else s.forward[:2]
        side = np.array([-f[1], f[0]]) * s.size[0] / 2
        edge = s.center[:2] + f * s.size[1] / 2
        c = np.array([edge - side, edge + side, edge + f * depth - side, edge + f * depth + side])
        zones.append(np.array([c.min(axis=0), c.max(axis=0)]))
    return zones


def _with_cushions(rng: np.random.Generator, piece: FurniturePiece) -> list[FurniturePiece]:
    """A seating piece and 0-3 cushions or books on its places (at the back or a side, off the center)."""
    out = [piece]
    for s in piece.seats:
        if rng.random() > (0.45 if piece.kind == "sofa" else 0.15):
            continue
        f, side = s.forward[:2], np.array([-s.forward[1], s.forward[0]])
        if s.has_backrest and rng.random() < 0.7:  # a cushion against the backrest, toward one side
            c = hh.make_clutter("cushion", rng, z0=s.height + 0.002)
            t = c.mesh.extents[0]
            xy = s.center[:2] - f * (s.size[1] / 2 - t / 2 - 0.004) + side * rng.uniform(-0.1, 0.1) * s.size[0]
        else:  # a book near a front corner of the place
            c = hh.make_clutter("book", rng, z0=s.height + 0.002)
            xy = s.center[:2] + f * (s.size[1] / 2 - 0.09) + side * float(rng.choice([-1, 1])) * (s.size[0] / 2 - 0.12)
        out.append(c.moved(xy, float(np.arctan2(f[1], f[0]))))
    return out


def _corner_sofa(rng: np.random.Generator) -> _Group:
    sofa = make_piece("sofa", rng)
    pieces = _with_cushions(rng, sofa)
    end = float(rng.choice([-1.0, 1.0]))  # the arm that goes into the corner: -Y or +Y
    lo, hi = sofa.footprint
    if rng.random() < 0.7:  # a side table against the other arm
        table = hh.make_side_table(rng)
        tlo, thi = table.footprint
        y = (lo[1] - thi[1] - 0.002) if end > 0 else (hi[1] - tlo[1] + 0.002)
        table = table.moved((lo[0] - tlo[0] + 0.002, y), 0.0)
        pieces += [table] + _on_top(rng, table, ("lamp", "book", "cup"), 2)
    return _Group(pieces, _front_zone(sofa.seats, 0.6), snap=np.array([0.0, end]))


def _wall_sofa(rng: np.random.Generator) -> _Group:
    """A sofa with its back to a wall (anywhere along it) and side tables against one or both arms."""
    sofa = make_piece("sofa", rng)
    pieces = _with_cushions(rng, sofa)
    lo, hi = sofa.footprint
    for end in (-1.0, 1.0):
        if rng.random() < 0.5:
            table = hh.make_side_table(rng)
            tlo, thi = table.footprint
            y = (lo[1] - thi[1] - 0.002) if end < 0 else (hi[1] - tlo[1] + 0.002)
            table = table.moved((lo[0] - tlo[0] + 0.002, y), 0.0)
            pieces += [table] + _on_top(rng, table, ("lamp", "book", "cup"), 2)
    return _Group(pieces, _front_zone(sofa.seats, 0.6))


def _tv_stand(rng: np.random.Generator) -> _Group:
    """A low cabinet against a wall (0.40-0.60 m, seat height: a hard negative) with a TV and things on it."""
    stand = hh.make_tv_stand(rng)
    lo, hi = stand.footprint
    tv = hh.make_clutter("tv", rng, z0=stand.mesh.bounds[1, 2] + 0.002)
    tv = tv.moved(((lo[0] + hi[0]) / 2 - 0.03, float(rng.uniform(-0.1, 0.1)) * (hi[1] - lo[1])), 0.0)
    things = [t for t in _on_top(rng, stand, ("book", "vase", "box"), 2)
              if _apart(t.footprint, tv.footprint, 0.01)]
    return _Group([stand, tv] + things, [np.array([[hi[0], lo[1]], [hi[0] + 0.8, hi[1]]])])


def _sectional(rng: np.random.Generator) -> _Group:
    sofa = hh.make_sectional(rng)
    return _Group(_with_cushions(rng, sofa), _front_zone(sofa.seats, 0.6), snap=np.array([0.0, -1.0]))


def _armchair(rng: np.random.Generator) -> _Group:
    chair = make_chair(str(rng.choice(["armchair", "barrel"])), rng)
    return _Group(_with_cushions(rng, chair), _front_zone(chair.seats, 0.6),
                  snap=None if rng.random() < 0.6 else np.array([0.0, float(rng.choice([-1, 1]))]))


def _shelf(rng: np.random.Generator) -> _Group:
    shelf = make_piece("shelf", rng)
    lo, hi = shelf.footprint
    return _Group([shelf], [np.array([[hi[0], lo[1]], [hi[0] + 0.5, hi[1]]])])


def _bed(rng: np.random.Generator) -> _Group:
    bed = hh.make_bed(rng)
    lo, hi = bed.footprint
    pieces = [bed]
    corner = rng.random() < 0.4
    for sy in ((-1.0,) if corner else (-1.0, 1.0)):  # nightstands beside the headboard (one when in a corner)
        if rng.random() < 0.8:
            ns = hh.make_side_table(rng, nightstand=True)
            nlo, nhi = ns.footprint
            y = hi[1] - nlo[1] + 0.002 if sy > 0 else lo[1] - nhi[1] - 0.002
            ns = ns.moved((lo[0] - nlo[0], y), 0.0)
            pieces += [ns] + _on_top(rng, ns, ("lamp", "book", "cup"), 2)
    zones = [np.array([[hi[0], lo[1]], [hi[0] + 0.6, hi[1]]])]
    return _Group(pieces, zones, snap=np.array([0.0, 1.0]) if corner else None)


def _desk(rng: np.random.Generator) -> _Group:
    desk = hh.make_dining_table(rng, length=rng.uniform(1.0, 1.4), width=rng.uniform(0.6, 0.7), style="desk")
    # The desk's long side goes to the wall: turn it so its length runs along Y.
    desk = desk.moved((0.0, 0.0), np.pi / 2)
    lo, hi = desk.footprint
    desk = desk.moved((-lo[0], 0.0), 0.0)
    chair = _tucked_chair(rng, desk, side=+1, along=0.0)
    pieces = [desk] + _on_top(rng, desk, ("laptop", "book", "lamp", "cup"), 3) + [chair]
    return _Group(pieces, _front_zone(chair.seats, 0.5, behind=True))


def _tucked_chair(rng: np.random.Generator, table: FurniturePiece, *, side: int, along: float,
                  axis: int = 0, seat: FurniturePiece | None = None) -> FurniturePiece:
    """A chair (or ``seat``: a bench) at ``table`` (axis-aligned) facing it from its ``side`` (+1/-1) of ``axis``.

    Pushed in (70 %: the seat 0.08 m to nearly its whole depth, a bench to 60 % of it, under
    the top; tag ``under_table``) or pulled out 0.02-0.3 m; ``along`` is its position along
    the side, metres from the table's centre; ``axis`` 0 puts it at an x end, 1 at a y side.
    """
    chair = seat if seat is not None else make_chair(str(rng.choice(["plain", "high_back_slatted"])), rng,
                                                     seat_height=rng.uniform(0.42, 0.5))
    d = chair.mesh.extents[0]
    back = d - chair.seats[0].size[1]
    pushed = rng.random() < 0.7
    deepest = d - back - 0.03 if chair.seats[0].has_backrest else 0.6 * d
    p = rng.uniform(0.08, deepest) if pushed else -rng.uniform(0.02, 0.3)
    lo, hi = table.footprint
    c = (lo + hi) / 2
    edge = hi[axis] if side > 0 else lo[axis]
    xy = c.copy()
    xy[axis] = edge + side * (d / 2 - p)
    xy[1 - axis] = c[1 - axis] + along
    jitter = 0.0 if seat is not None else rng.uniform(-1, 1) * np.radians(3 if pushed else 10)
    yaw = np.arctan2(*(-side * np.eye(2)[axis])[::-1]) + jitter
    return chair.moved(xy, float(yaw))


def _dining(rng: np.random.Generator) -> _Group:
    table = hh.make_dining_table(rng)
    lo, hi = table.footprint
    L, W = hi - lo
    against = rng.random() < 0.35  # one end against a wall: no chair there
    chairs = []
    k = max(1, int((L - 0.2 + 0.06) // 0.58))
    bench_side = int(rng.choice([-1, 1])) if L >= 1.45 and rng.random() < 0.3 else 0
    for side in (-1, 1):
        if side == bench_side:  # a backless bench along this side, between the legs, facing the table
            n = int((L - 0.2) // 0.6)
            bench = make_piece("bench", rng, places=n, seat_height=float(rng.uniform(0.42, 0.48)))
            chairs.append(_tucked_chair(rng, table, side=side, along=0.0, axis=1, seat=bench))
            continue
        for along in (np.arange(k) - (k - 1) / 2) * (L - 0.2) / max(k, 1):
            if rng.random() < 0.9:
                chairs.append(_tucked_chair(rng, table, side=side, along=float(along), axis=1))
    if W >= 0.78 and rng.random() < 0.5:
        for side in ((1,) if against else (-1, 1)):
            chairs.append(_tucked_chair(rng, table, side=side, along=0.0, axis=0))
    pieces = [table] + _on_top(rng, table, ("bowl", "cup", "vase", "book", "laptop"), 3) + chairs
    zones = [z for ch in chairs for z in _front_zone(ch.seats, 0.45, behind=True)]
    group = _Group(pieces, zones, wall=against)
    return group  # against a wall: its local -X end, the table's end without a chair, goes to it


def _wall_counter(rng: np.random.Generator) -> _Group:
    counter = hh.make_counter(rng, float(rng.uniform(1.4, 3.0)), height=float(rng.uniform(0.88, 0.95)))
    lo, hi = counter.footprint
    pieces = [counter] + _on_top(rng, counter, ("bowl", "box", "cup", "vase"), 4)
    return _Group(pieces, [np.array([[hi[0], lo[1]], [hi[0] + 0.8, hi[1]]])],
                  snap=None if rng.random() < 0.5 else np.array([0.0, float(rng.choice([-1, 1]))]))


def _bar(rng: np.random.Generator) -> _Group:
    """A breakfast bar (against a wall or free-standing) with 2-4 bar stools under its overhang."""
    n = int(rng.integers(2, 5))
    spacing = float(rng.uniform(0.5, 0.62))
    seat_h = float(rng.uniform(0.80, 0.85)) if rng.random() < 0.15 else float(rng.uniform(0.65, 0.80))
    top = seat_h + float(rng.uniform(0.25, 0.30))
    overhang = float(rng.uniform(0.25, 0.35))
    counter = hh.make_counter(rng, n * spacing + float(rng.uniform(0.1, 0.5)), height=top, overhang=overhang)
    lo, hi = counter.footprint
    front = hi[0] - overhang
    pieces = [counter] + _on_top(rng, counter, ("bowl", "cup", "box"), 2, x_max=front)
    stools = []
    for along in (np.arange(n) - (n - 1) / 2) * spacing:
        stool = hh.make_bar_stool(rng, seat_height=float(np.clip(seat_h + rng.uniform(-0.01, 0.01), 0.65, 0.85)))
        r = stool.mesh.extents[1] / 2
        x = front + r + float(rng.uniform(0.02, 0.08))
        stools.append(stool.moved((x, along + float(rng.uniform(-0.03, 0.03))), np.pi))  # faces the counter (-X)
    zones = [z for st in stools for z in _front_zone(st.seats, 0.45, behind=True)]
    wall = rng.random() < 0.5
    if not wall:  # an island: a walkway behind it too
        zones.append(np.array([[lo[0] - 0.7, lo[1]], [lo[0], hi[1]]]))
    return _Group(pieces + stools, zones, wall=wall)


def _on_top(rng: np.random.Generator, support: FurniturePiece, kinds: tuple[str, ...], most: int, *,
            x_max: float | None = None) -> list[FurniturePiece]:
    """0-``most`` small objects on the top of an axis-aligned ``support``, apart from each other."""
    lo, hi = support.mesh.bounds
    top = hi[2] + 0.002
    if x_max is not None:
        hi = hi.copy()
        hi[0] = min(hi[0], x_max)
    out: list[FurniturePiece] = []
    for _ in range(int(rng.integers(0 if most > 1 else 1, most + 1))):
        item = hh.make_clutter(str(rng.choice(kinds)), rng, z0=top)
        for _ in range(10):
            yaw = float(rng.uniform(-np.pi, np.pi))
            probe = item.moved((0.0, 0.0), yaw)
            plo, phi = probe.footprint
            room = (hi[:2] - lo[:2]) - (phi - plo) - 0.02
            if np.any(room <= 0):
                break
            xy = lo[:2] + 0.01 - plo + rng.uniform(0, 1, 2) * room
            cand = probe.moved(xy, 0.0)
            if all(_apart(cand.footprint, o.footprint, 0.01) for o in out):
                out.append(cand)
                break
    return out


# --- placement ----------------------------------------------------------------------------

def _apart(a: np.ndarray, b: np.ndarray, gap: float = 0.0) -> bool:
    """Whether (2, 2) boxes a and b are at least ``gap`` apart on some axis (touching: gap 0 allowed)."""
    return bool(np.any(a[0] >= b[1] + gap - 1e-9) or np.any(b[0] >= a[1] + gap - 1e-9))


def _place(rng: np.random.Generator, build, room: Rect, plan: FloorPlan, placed: list[_Group],
           keep_free: list[np.ndarray], params: HardParams, cache: dict) -> _Group | None:
    """Place one group in ``room``: back to a wall (pushed into a corner if it has a ``snap``) or free."""
    group = build(rng)
    t = params.touch_m
    rlo, rhi = np.asarray(room.lo), np.asarray(room.hi)
    for _ in range(params.tries_per_group):
        if group.wall:
            side = int(rng.integers(4))  # 0: -X wall, 1: +X, 2: -Y, 3: +Y; the group's back (-X) to it
            yaw = (0.0, np.pi, np.pi / 2, -np.pi / 2)[side]
        else:
            side, yaw = -1, float(rng.choice([0.0, np.pi / 2, np.pi, -np.pi / 2]))
        turned = group.moved((0.0, 0.0), yaw)
        lo, hi = turned.bounds()
        span = (rhi - rlo) - (hi - lo) - 2 * t
        if np.any(span < 0):
            continue
        xy = rlo + t - lo + rng.uniform(0, 1, 2) * span  # anywhere inside
        if side >= 0:
            axis = side // 2
            xy[axis] = (rlo[axis] + t - lo[axis]) if side % 2 == 0 else (rhi[axis] - t - hi[axis])
            if turned.snap is not None:
                other = 1 - axis
                end = np.sign(turned.snap[other])
                xy[other] = (rhi[other] - t - hi[other]) if end > 0 else (rlo[other] + t - lo[other])
        cand = turned.moved(xy, 0.0)
        if _fits(cand, room, plan, placed, keep_free, params, cache):
            return cand
    return None


def _fits(cand: _Group, room: Rect, plan: FloorPlan, placed: list[_Group], keep_free: list[np.ndarray],
          params: HardParams, cache: dict) -> bool:
    box = cand.bounds()
    if any(not _apart(box, z) for z in keep_free):
        return False
    for g in placed:
        if not _apart(box, g.bounds()) or any(not _apart(box, z) for z in g.zones):
            return False
        if any(not _apart(z, g.bounds()) for z in cand.zones):
            return False
    for z in cand.zones:
        corners = np.array([z[0], [z[1, 0], z[0, 1]], z[1], [z[0, 0], z[1, 1]]])
        if not np.all(plan.free(corners, -1e-6)):
            return False
    return reachable([p for g in placed for p in g.pieces] + cand.pieces, plan, radius=params.body_radius_m,
                     cell=params.grid_m, cache=cache)


# --- checks and ids -----------------------------------------------------------------------

def _finish(rng: np.random.Generator, pieces: list[FurniturePiece], plan: FloorPlan,
            params: HardParams) -> list[FurniturePiece]:
    """Drop pieces that intersect (exact booleans), tag seats by walls and contact, order and number."""
    del rng  # Unused.
    kept = _drop_intersecting(pieces, plan)
    seating = [p for p in kept if p.seats]
    others = [p for p in kept if not p.seats and p.kind != "other"]
    clutter = [p for p in kept if p.kind == "other"]
    ordered = seating + others + clutter
    out = []
    for i, p in enumerate(ordered):
        extra = _contact_tags(p, ordered, plan, params.touch_m + 0.003)
        seats = [replace(s, object_id=i, tags=tuple(dict.fromkeys(s.tags + extra + _seat_tags(s, ordered))))
                 for s in p.seats]
        out.append(replace(p, id=i, seats=seats))
    return out


def _manifold(mesh):
    import manifold3d

    return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32),
                                               tri_verts=np.asarray(mesh.faces, np.uint32)))


def _drop_intersecting(pieces: list[FurniturePiece], plan: FloorPlan) -> list[FurniturePiece]:
    """Pieces in order, each dropped if it cuts a wall or an earlier kept piece (or rests on a dropped one)."""
    kept: list[FurniturePiece] = []
    solids = []
    for p in pieces:
        corners = np.array([[x, y] for x in p.footprint[:, 0] for y in p.footprint[:, 1]])
        if not np.all(plan.free(corners, 0.0)):
            continue
        m = _manifold(p.mesh)
        b = p.mesh.bounds
        clash = False
        for q, mq in zip(kept, solids):
            qb = q.mesh.bounds
            if np.all(b[0] < qb[1]) and np.all(qb[0] < b[1]) and (m ^ mq).volume() > 1e-9:
                clash = True
                break
        if p.kind == "other":  # clutter must rest on a kept piece
            below = [q for q in kept if q.kind != "other" and abs(q.mesh.bounds[1, 2] - b[0, 2]) < 0.5
                     and not _apart(q.footprint, p.footprint)]
            clash = clash or not below
        if not clash:
            kept.append(p)
            solids.append(m)
    return kept


def _contact_tags(p: FurniturePiece, pieces: list[FurniturePiece], plan: FloorPlan, tol: float) -> tuple[str, ...]:
    """Tags a seating piece gets from where it stands (see ``scenesit.schema.Seat.tags``)."""
    if not p.seats:
        return ()
    lo, hi = p.footprint
    room = next((r for r in plan.rooms if np.all(r.contains(np.array([lo, hi]), -1e-6))), None)
    walls = 0
    if room is not None:
        walls = int(np.sum(np.abs(lo - np.asarray(room.lo)) < tol)) + int(np.sum(np.abs(np.asarray(room.hi) - hi) < tol))
    tags = ("in_corner", "against_wall") if walls >= 2 else (("against_wall",) if walls == 1 else ())
    others = [q for q in pieces if q is not p and q.kind != "other"]
    if any(not _apart(p.footprint, q.footprint, tol) for q in others):
        tags += ("touching",)
    return tags


def _seat_tags(s: Seat, pieces: list[FurniturePiece]) -> tuple[str, ...]:
    """Tags of one place from the pieces over and on it: under a table / counter top, cushion on it."""
    tags: tuple[str, ...] = ()
    f, side = s.forward[:2], np.array([-s.forward[1], s.forward[0]])
    front = s.center[:2] + f * (s.size[1] / 2 - 0.03)  # just inside the front edge of the place
    for q in pieces:
        qlo, qhi = q.mesh.bounds
        over = np.all((front >= qlo[:2]) & (front <= qhi[:2])) and qhi[2] > s.height + 0.15
        if q.kind == "table" and over:
            tags += ("under_table",)
        elif q.kind == "counter" and over:
            tags += ("under_counter",)
        elif q.kind == "other" and abs(qlo[2] - s.height) < 0.01:
            rel = (q.mesh.bounds.mean(axis=0)[:2] - s.center[:2])
            if abs(rel @ f) <= s.size[1] / 2 and abs(rel @ side) <= s.size[0] / 2:
                tags += ("cushion",)
    return tags
