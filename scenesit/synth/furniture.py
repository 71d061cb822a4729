"""Parametric furniture: chairs, stools, benches, sofas, tables, shelves, with their true seats.

Every piece is a union of boxes and cylinders (manifold3d boolean union, so each mesh is
watertight), built at the origin in its own frame: metres, +Z up, floor z = 0, footprint
centred on the origin, forward = +X (a seated person faces +X; the backrest is on the -X side).
``FurniturePiece.moved`` places it in a room.

Seat ground-truth conventions (the seat detector reproduces these):

- ``center``: middle of the place's horizontal sittable top surface. For a seat with a
  backrest it is the middle of the region in front of the backrest and between the
  armrests; ``center[2]`` is the top surface height, ``height`` the same number,
  ``size`` = (width, depth) of that region, in metres.
- ``forward``: unit, horizontal, pointing away from the backrest. Backless seats have no
  intrinsic front, so the room fixes it (``scenesit.synth.rooms``): a stool faces from its
  seat centre toward the centre of the room's floor rectangle; a backless bench faces the
  one of the two perpendiculars to its long axis that points more toward the room centre.
  At the origin (before placement) they face +X.
- Sofas and benches carry ``conventions.n_places(width)`` places of equal width along the
  seat, one ``Seat`` each, all with the piece's ``object_id``.
- Seat heights are 0.38-0.55 m; armrests top out at 0.60-0.70 m; tables (top 0.70-0.78 m)
  and shelves are objects without seats. No coffee tables: a detector cannot tell a
  0.45 m table from a bench.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import trimesh

from scenesit.conventions import n_places, yaw_rotation
from scenesit.schema import Seat
from scenesit.synth.solids import box, cylinder, union

CHAIR_STYLES_TRAIN: tuple[str, ...] = ("plain", "armchair", "stool_round", "stool_square", "bench")
"""Seating styles the controllers train on (``make_chair``)."""
CHAIR_STYLES_HELDOUT: tuple[str, ...] = ("barrel", "high_back_slatted", "stool_pedestal")
"""Seating styles never used in training, for ``evaluate --chairs heldout``."""
PIECE_KINDS: tuple[str, ...] = ("chair", "stool", "sofa", "bench", "table", "shelf")
"""Kinds ``make_piece`` builds."""

SEAT_HEIGHT_RANGE = (0.38, 0.55)
"""Seat top surface height range, metres."""
ARM_HEIGHT_RANGE = (0.60, 0.70)
"""Armrest top height range, metres."""
TABLE_HEIGHT_RANGE = (0.70, 0.78)
"""Table top height range, metres."""

_PALETTE = {
    "wood": ((150, 105, 65), (120, 80, 50), (190, 150, 100), (95, 65, 40)),
    "fabric": ((70, 90, 120), (140, 60, 55), (95, 110, 80), (150, 140, 125), (60, 60, 65)),
    "metal": ((170, 170, 175), (45, 45, 50)),
    "white": ((225, 222, 215), (200, 200, 195)),
}


@dataclass
class FurniturePiece:
    """One piece of furniture and its true seats.

    Attributes:
        id: object id (``SceneObject.id``, ``Seat.object_id``; the scan label of its points).
        kind: chair, stool, sofa, bench, table, shelf, bed, counter or other (clutter).
        mesh: watertight triangle mesh, world (or piece) frame, metres, Z up, floor z = 0.
        seats: true seats (empty for tables and shelves), same frame as ``mesh``.
        style: style name, e.g. "plain", "barrel", "sofa_cushions".
        color: (3,) uint8 RGB base colour of the piece.
    """

    id: int
    kind: str
    mesh: trimesh.Trimesh
    seats: list[Seat]
    style: str
    color: np.ndarray = field(default_factory=lambda: np.array([150, 150, 150], dtype=np.uint8))

    def moved(self, xy, yaw: float, *, piece_id: int | None = None) -> "FurniturePiece":
        """A copy rotated by ``yaw`` radians about +Z, then translated by ``xy`` metres.

        Args:
            xy: (2,) float, metres, where the piece's origin goes (on the floor).
            yaw: rotation about +Z, radians (forward +X turns to (cos yaw, sin yaw)).
            piece_id: the copy's id (and its seats' ``object_id``); default keeps ``id``.
        """
        rot = yaw_rotation(yaw)
        shift = np.array([xy[0], xy[1], 0.0], dtype=np.float64)
        matrix = np.eye(4)
        matrix[:3, :3], matrix[:3, 3] = rot, shift
        new_id = self.id if piece_id is None else int(piece_id)
        seats = [replace(s, object_id=new_id, center=rot @ s.center + shift, forward=rot @ s.forward,
                         center_input=None) for s in self.seats]
        return replace(self, id=new_id, mesh=self.mesh.copy().apply_transform(matrix), seats=seats)

    @property
    def footprint(self) -> np.ndarray:
        """(2, 2) float64 [[xmin, ymin], [xmax, ymax]], metres: xy bounds of the mesh."""
        return self.mesh.bounds[:, :2].copy()


def make_chair(style: str, rng: np.random.Generator, *, seat_height: float | None = None) -> FurniturePiece:
    """A procedural seat of one style at the origin, facing +X.

    Args:
        style: one of ``CHAIR_STYLES_TRAIN + CHAIR_STYLES_HELDOUT``.
        rng: the random source of every dimension.
        seat_height: seat top height, metres; default drawn from ``SEAT_HEIGHT_RANGE``.

    Returns:
        The piece (id 0); its kind is chair, stool or bench by style.

    Raises:
        ValueError: unknown style or a seat height outside 0.25-0.75 m.
    """
    builders = {"plain": _plain_chair, "armchair": _armchair, "high_back_slatted": _high_back_chair,
                "barrel": _barrel_chair, "stool_round": _round_stool, "stool_square": _square_stool,
                "stool_pedestal": _pedestal_stool, "bench": _bench}
    if style not in builders:
        raise ValueError(f"`style` should be one of {CHAIR_STYLES_TRAIN + CHAIR_STYLES_HELDOUT}: got {style!r}")
    h = _seat_height(rng, seat_height)
    return builders[style](rng, h)


def make_piece(kind: str, rng: np.random.Generator, *, style: str | None = None,
               seat_height: float | None = None, places: int | None = None) -> FurniturePiece:
    """A procedural piece of any kind at the origin, facing +X.

    Args:
        kind: one of ``PIECE_KINDS``.
        rng: the random source.
        style: for chair/stool, a ``make_chair`` style (default drawn); for sofa
            "sofa_cushions" or "sofa_slab"; ignored for other kinds.
        seat_height: seat top height, metres (seating kinds only).
        places: number of places of a sofa or bench (2 or 3; default drawn).

    Raises:
        ValueError: unknown kind.
    """
    if kind == "chair":
        return make_chair(style or str(rng.choice(["plain", "armchair", "high_back_slatted", "barrel"])),
                          rng, seat_height=seat_height)
    if kind == "stool":
        return make_chair(style or str(rng.choice(["stool_round", "stool_square", "stool_pedestal"])),
                          rng, seat_height=seat_height)
    n = int(places) if places is not None else int(rng.integers(2, 4))
    if kind == "bench":
        return _bench(rng, _seat_height(rng, seat_height), places=n)
    if kind == "sofa":
        return _sofa(rng, _seat_height(rng, seat_height, hi=0.48), places=n,
                     cushions=(style or str(rng.choice(["sofa_cushions", "sofa_slab"]))) == "sofa_cushions")
    if kind == "table":
        return _table(rng)
    if kind == "shelf":
        return _shelf(rng)
    raise ValueError(f"`kind` should be one of {PIECE_KINDS}: got {kind!r}")


# --- helpers ------------------------------------------------------------------------------

def _centered(mesh: trimesh.Trimesh, seats: list[Seat]) -> tuple[trimesh.Trimesh, list[Seat]]:
    """Shift mesh and seats so the xy footprint is centred on the origin."""
    shift = np.zeros(3)
    shift[:2] = -mesh.bounds[:, :2].mean(axis=0)
    mesh.apply_translation(shift)
    return mesh, [replace(s, center=s.center + shift) for s in seats]


def _piece(kind: str, style: str, parts, seats: list[Seat], rng: np.random.Generator,
           material: str) -> FurniturePiece:
    mesh, seats = _centered(union(parts), seats)
    colors = _PALETTE[material]
    base = np.asarray(colors[int(rng.integers(len(colors)))], dtype=np.float64)
    color = np.clip(base + rng.normal(0.0, 8.0, 3), 0, 255).astype(np.uint8)
    return FurniturePiece(id=0, kind=kind, mesh=mesh, seats=seats, style=style, color=color)


def _seat(kind: str, x: float, y: float, z: float, width: float, depth: float, backrest: bool,
          seat_id: int = 0) -> Seat:
    return Seat(id=seat_id, object_id=0, kind=kind, center=[x, y, z], forward=[1.0, 0.0, 0.0],
                size=[width, depth], height=z, has_backrest=backrest)


def _seat_height(rng: np.random.Generator, seat_height: float | None, hi: float = SEAT_HEIGHT_RANGE[1]) -> float:
    if seat_height is None:
        return float(rng.uniform(SEAT_HEIGHT_RANGE[0], hi))
    if not 0.25 <= float(seat_height) <= 0.75:
        raise ValueError(f"`seat_height` should be 0.25-0.75 m: got {seat_height!r}")
    return float(seat_height)


def _legs(rng: np.random.Generator, half_x: float, half_y: float, top: float, *, inset: float = 0.02,
          round_legs: bool | None = None) -> list:
    """Four legs from the floor to ``top`` under a rectangle of half extents (half_x, half_y)."""
    r = float(rng.uniform(0.012, 0.025))  # thin legs, as real scans see them
    round_legs = bool(rng.random() < 0.5) if round_legs is None else round_legs
    out = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            x, y = sx * (half_x - inset - r), sy * (half_y - inset - r)
            out.append(cylinder(x, y, 0.0, top, r) if round_legs else box([x - r, y - r, 0], [x + r, y + r, top]))
    return out


# --- seats -------------------------------------------------------------------------------

def _chair_frame(rng: np.random.Generator, h: float, *, back_extra: tuple[float, float],
                 width: tuple[float, float] = (0.42, 0.52)):
    """Seat slab, legs, back posts of a four-legged chair of ``width`` range (m); returns (parts, dims)."""
    w, d = rng.uniform(*width), rng.uniform(0.40, 0.50)
    ts, tb = rng.uniform(0.03, 0.06), rng.uniform(0.03, 0.05)
    top = h + rng.uniform(*back_extra)
    parts = [box([-d / 2, -w / 2, h - ts], [d / 2, w / 2, h])]
    parts += _legs(rng, d / 2, w / 2, h - ts + 0.005, inset=0.0)
    post = rng.uniform(0.025, 0.04)
    for sy in (-1, 1):  # back posts: the back legs carried up to the top rail
        y0, y1 = sorted((sy * w / 2, sy * (w / 2 - post)))
        parts.append(box([-d / 2, y0, 0.0], [-d / 2 + tb, y1, top]))
    parts.append(box([-d / 2, -w / 2, top - rng.uniform(0.05, 0.1)], [-d / 2 + tb, w / 2, top]))
    return parts, (w, d, tb, top)


def _plain_chair(rng: np.random.Generator, h: float) -> FurniturePiece:
    parts, (w, d, tb, top) = _chair_frame(rng, h, back_extra=(0.35, 0.5))
    parts.append(box([-d / 2, -w / 2, h + rng.uniform(0.12, 0.2)], [-d / 2 + tb, w / 2, top]))
    seat = _seat("chair", tb / 2, 0.0, h, w, d - tb, True)
    return _piece("chair", "plain", parts, [seat], rng, str(rng.choice(["wood", "metal", "white"])))


def _armchair(rng: np.random.Generator, h: float) -> FurniturePiece:
    # Wider than a plain chair: 0.46 m or more must stay between the arms for a seated pelvis
    # (the humanoid's hips are 0.36 m wide, and scanned armrests come out a little fat).
    parts, (w, d, tb, top) = _chair_frame(rng, h, back_extra=(0.35, 0.5), width=(0.60, 0.68))
    parts.append(box([-d / 2, -w / 2, h + 0.1], [-d / 2 + tb, w / 2, top]))
    arm_top = max(float(rng.uniform(*ARM_HEIGHT_RANGE)), h + 0.15)
    aw = float(rng.uniform(0.04, 0.07))
    for sy in (-1, 1):  # arm rail on the seat edge, on a front post
        y0, y1 = sorted((sy * w / 2, sy * (w / 2 - aw)))
        parts.append(box([-d / 2, y0, arm_top - 0.04], [d / 2, y1, arm_top]))
        parts.append(box([d / 2 - 0.04, y0, h - 0.01], [d / 2, y1, arm_top]))
    seat = _seat("chair", tb / 2, 0.0, h, w - 2 * aw, d - tb, True)
    return _piece("chair", "armchair", parts, [seat], rng, str(rng.choice(["wood", "fabric"])))


def _high_back_chair(rng: np.random.Generator, h: float) -> FurniturePiece:
    parts, (w, d, tb, top) = _chair_frame(rng, h, back_extra=(0.55, 0.75))
    n = int(rng.integers(3, 7))
    slat = float(rng.uniform(0.02, 0.04))
    for y in np.linspace(-w / 2 + 0.06, w / 2 - 0.06, n):  # vertical slats between seat and top rail
        parts.append(box([-d / 2 + 0.005, y - slat / 2, h - 0.01], [-d / 2 + tb - 0.005, y + slat / 2, top]))
    seat = _seat("chair", tb / 2, 0.0, h, w, d - tb, True)
    return _piece("chair", "high_back_slatted", parts, [seat], rng, "wood")


def _barrel_chair(rng: np.random.Generator, h: float) -> FurniturePiece:
    """Tub chair: round base and cushion, a wall wrapping the back half."""
    radius, wall = float(rng.uniform(0.30, 0.36)), float(rng.uniform(0.06, 0.1))
    cushion = float(rng.uniform(0.06, 0.12))
    back_top = h + float(rng.uniform(0.25, 0.35))
    parts = [cylinder(0, 0, 0.0, h - cushion + 0.005, radius), cylinder(0, 0, h - cushion, h, radius)]
    ring = cylinder(0, 0, h - 0.01, back_top, radius) - cylinder(0, 0, h - 0.02, back_top + 0.01, radius - wall)
    parts.append(ring.trim_by_plane([-1.0, 0.0, 0.0], 0.0))
    inner = radius - wall
    seat = _seat("chair", (radius - inner) / 2, 0.0, h, 2 * inner, radius + inner, True)
    return _piece("chair", "barrel", parts, [seat], rng, "fabric")


def _round_stool(rng: np.random.Generator, h: float) -> FurniturePiece:
    radius, ts = float(rng.uniform(0.15, 0.2)), float(rng.uniform(0.03, 0.05))
    parts = [cylinder(0, 0, h - ts, h, radius)]
    leg_r, ring = float(rng.uniform(0.012, 0.02)), radius * 0.75
    for a in np.arange(4) * np.pi / 2 + np.pi / 4:
        parts.append(cylinder(ring * np.cos(a), ring * np.sin(a), 0.0, h - ts + 0.005, leg_r))
    seat = _seat("stool", 0.0, 0.0, h, 2 * radius, 2 * radius, False)
    return _piece("stool", "stool_round", parts, [seat], rng, str(rng.choice(["wood", "metal"])))


def _square_stool(rng: np.random.Generator, h: float) -> FurniturePiece:
    side, ts = float(rng.uniform(0.30, 0.40)), float(rng.uniform(0.03, 0.05))
    parts = [box([-side / 2, -side / 2, h - ts], [side / 2, side / 2, h])]
    parts += _legs(rng, side / 2, side / 2, h - ts + 0.005, round_legs=False)
    rail_z = float(rng.uniform(0.15, 0.25))  # footrest rails between the legs
    for sy in (-1, 1):
        y = sy * (side / 2 - 0.04)
        parts.append(box([-side / 2 + 0.03, y - 0.01, rail_z], [side / 2 - 0.03, y + 0.01, rail_z + 0.02]))
    seat = _seat("stool", 0.0, 0.0, h, side, side, False)
    return _piece("stool", "stool_square", parts, [seat], rng, "wood")


def _pedestal_stool(rng: np.random.Generator, h: float) -> FurniturePiece:
    radius, ts = float(rng.uniform(0.16, 0.21)), float(rng.uniform(0.05, 0.08))
    parts = [cylinder(0, 0, h - ts, h, radius), cylinder(0, 0, 0.0, h - ts + 0.005, float(rng.uniform(0.03, 0.05))),
             cylinder(0, 0, 0.0, 0.02, radius * float(rng.uniform(0.9, 1.1)))]
    seat = _seat("stool", 0.0, 0.0, h, 2 * radius, 2 * radius, False)
    return _piece("stool", "stool_pedestal", parts, [seat], rng, str(rng.choice(["metal", "fabric"])))


def _bench(rng: np.random.Generator, h: float, *, places: int | None = None) -> FurniturePiece:
    """Backless bench, long axis along Y, 2-3 places."""
    n = int(rng.integers(2, 4)) if places is None else int(places)
    width = n * float(rng.uniform(0.50, 0.60))
    depth, ts = float(rng.uniform(0.35, 0.45)), float(rng.uniform(0.04, 0.06))
    parts = [box([-depth / 2, -width / 2, h - ts], [depth / 2, width / 2, h])]
    if rng.random() < 0.5:  # slab ends
        for sy in (-1, 1):
            y0, y1 = sorted((sy * (width / 2 - 0.05), sy * (width / 2 - 0.09)))
            parts.append(box([-depth / 2 + 0.02, y0, 0.0], [depth / 2 - 0.02, y1, h - ts + 0.005]))
    else:
        parts += _legs(rng, depth / 2, width / 2, h - ts + 0.005, inset=0.03)
    seats = _places("bench", width, depth, h, 0.0, False)
    return _piece("bench", "bench", parts, seats, rng, "wood")


def _places(kind: str, width: float, depth: float, h: float, x: float, backrest: bool) -> list[Seat]:
    """``n_places(width)`` equal places along Y, centred at ``x``."""
    n = n_places(width)
    step = width / n
    return [_seat(kind, x, -width / 2 + (i + 0.5) * step, h, step, depth, backrest, i) for i in range(n)]


def _sofa(rng: np.random.Generator, h: float, *, places: int, cushions: bool) -> FurniturePiece:
    """Sofa: base on short feet, seat cushions (or one slab), backrest, two arms."""
    seat_w = places * float(rng.uniform(0.55, 0.62))
    arm_w, depth = float(rng.uniform(0.12, 0.22)), float(rng.uniform(0.80, 0.95))
    back_t, cushion = float(rng.uniform(0.15, 0.25)), float(rng.uniform(0.08, 0.15))
    feet = float(rng.uniform(0.04, 0.1))
    arm_top = max(float(rng.uniform(*ARM_HEIGHT_RANGE)), h + 0.12)
    back_top = float(rng.uniform(0.75, 0.95))
    half = seat_w / 2 + arm_w
    parts = [box([-depth / 2, -half, feet], [depth / 2, half, h - cushion + 0.005])]
    parts += _legs(rng, depth / 2, half, feet + 0.005, inset=0.03)
    parts.append(box([-depth / 2, -half, feet], [-depth / 2 + back_t, half, back_top]))
    for sy in (-1, 1):
        y0, y1 = sorted((sy * half, sy * seat_w / 2))
        parts.append(box([-depth / 2, y0, feet], [depth / 2, y1, arm_top]))
    n_cushions = places if cushions else 1
    step = seat_w / n_cushions
    gap = 0.01 if cushions else 0.0  # separate cushions leave slits between places
    for i in range(n_cushions):
        y0 = -seat_w / 2 + i * step
        parts.append(box([-depth / 2 + back_t - 0.005, y0 + gap / 2, h - cushion], [depth / 2, y0 + step - gap / 2, h]))
    seats = _places("sofa", seat_w, depth - back_t, h, back_t / 2, True)
    return _piece("sofa", "sofa_cushions" if cushions else "sofa_slab", parts, seats, rng, "fabric")


# --- furniture without seats -------------------------------------------------------------

def _table(rng: np.random.Generator) -> FurniturePiece:
    h, tt = float(rng.uniform(*TABLE_HEIGHT_RANGE)), float(rng.uniform(0.025, 0.05))
    if rng.random() < 0.3:
        radius = float(rng.uniform(0.4, 0.6))
        parts = [cylinder(0, 0, h - tt, h, radius), cylinder(0, 0, 0.0, h - tt + 0.005, 0.05),
                 cylinder(0, 0, 0.0, 0.03, radius * 0.6)]
        style = "round"
    else:
        length, width = float(rng.uniform(0.8, 1.6)), float(rng.uniform(0.6, 0.9))
        parts = [box([-length / 2, -width / 2, h - tt], [length / 2, width / 2, h])]
        parts += _legs(rng, length / 2, width / 2, h - tt + 0.005, inset=0.04)
        style = "rectangular"
    return _piece("table", style, parts, [], rng, str(rng.choice(["wood", "white"])))


def _shelf(rng: np.random.Generator) -> FurniturePiece:
    """Open shelf, back panel on the -X side (against a wall), open toward +X."""
    width, depth = float(rng.uniform(0.6, 1.2)), float(rng.uniform(0.25, 0.4))
    height, t = float(rng.uniform(1.2, 2.0)), 0.02
    parts = [box([-depth / 2, -width / 2, 0.0], [-depth / 2 + t, width / 2, height])]
    for sy in (-1, 1):
        y0, y1 = sorted((sy * width / 2, sy * (width / 2 - t)))
        parts.append(box([-depth / 2, y0, 0.0], [depth / 2, y1, height]))
    for z in np.linspace(0.0, height - t, int(rng.integers(4, 7))):
        parts.append(box([-depth / 2, -width / 2, z], [depth / 2, width / 2, z + t]))
    return _piece("shelf", "open", parts, [], rng, str(rng.choice(["wood", "white"])))
