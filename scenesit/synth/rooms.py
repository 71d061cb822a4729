"""Procedural rooms with ground truth: walls, floor, tables, shelves and 1-6 seating objects.

This module lays out the ``easy`` rooms (the default, unchanged since the first benchmark);
``generate_room(seed, realism="hard")`` hands off to ``scenesit.synth.hard`` (floor plans
with several rooms, furniture against walls and each other). The rest of this docstring is
about easy rooms.

Room frame = world frame: metres, +Z up, floor top at z = 0, the interior is the rectangle
[-sx/2, sx/2] x [-sy/2, sy/2] (so the room centre is the origin). Walls stand outside it; there
is no ceiling (a scanner sees the walls, the floor and the furniture). Every piece stays
inside the interior, pieces keep apart by ``LayoutParams.gap_m``, and in front of every seat
a strip ``LayoutParams.approach_m`` deep and as wide as the place is free of furniture and
walls, so a person can walk up and sit. Backless seats get their ``forward`` here (see
``scenesit.synth.furniture`` for the seat conventions): stools face the room centre (and
stand at least ``LayoutParams.stool_center_m`` away from it), benches face the perpendicular
that points more toward the centre.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from scenesit.schema import SceneObject, Seat, SeatsDocument
from scenesit.synth.furniture import FurniturePiece, make_piece
from scenesit.synth.solids import box, union

if TYPE_CHECKING:
    from scenesit.synth.plans import FloorPlan

REALISMS: tuple[str, ...] = ("easy", "hard")
"""Room generators: ``easy`` (one rectangle, pieces apart) and ``hard`` (``scenesit.synth.hard``)."""


@dataclass(frozen=True)
class LayoutParams:
    """How rooms are laid out."""

    size_range: tuple[float, float] = (3.0, 8.0)  # interior side lengths, metres
    wall_height_range: tuple[float, float] = (2.4, 2.8)  # metres
    wall_thickness: float = 0.1  # metres
    floor_thickness: float = 0.1  # metres, slab below z = 0
    wall_margin_m: float = 0.03  # furniture to wall clearance, metres
    gap_m: float = 0.1  # furniture to furniture clearance, metres
    approach_m: float = 0.8  # free strip in front of each seat, metres
    stool_center_m: float = 1.0  # least distance of stools/benches from the room centre, metres
    tries_per_piece: int = 300
    restarts: int = 40


_SEATING_KINDS = ("chair", "chair", "chair", "stool", "sofa", "bench")  # draw weights: chairs most often
_FLOOR_COLORS = ((160, 130, 95), (120, 120, 125), (185, 165, 130), (95, 75, 60))
_WALL_COLORS = ((215, 210, 200), (200, 205, 210), (225, 215, 190))


@dataclass
class Room:
    """A procedural room.

    Attributes:
        seed: the seed it was generated from.
        size: (2,) float64, metres: interior side lengths along X and Y (of the plan's
            bounding box for a hard room; either way centred on the origin).
        pieces: furniture, world frame; seating objects first, ids 0..len-1 in order.
        structure: watertight floor slab (top at z = 0) and walls, world frame.
        wall_height: metres.
        floor_color, wall_color: (3,) uint8 RGB.
        realism: "easy" or "hard" (the generator it came from).
        plan: the floor plan of a hard room (rooms, doorways); None for an easy room.
    """

    seed: int
    size: np.ndarray
    pieces: list[FurniturePiece]
    structure: trimesh.Trimesh
    wall_height: float = 2.5
    floor_color: np.ndarray = field(default_factory=lambda: np.array(_FLOOR_COLORS[0], np.uint8))
    wall_color: np.ndarray = field(default_factory=lambda: np.array(_WALL_COLORS[0], np.uint8))
    realism: str = "easy"
    plan: FloorPlan | None = None

    @property
    def seats(self) -> list[Seat]:
        """All true seats, ids 0.. in piece order."""
        seats = [s for p in self.pieces for s in p.seats]
        return [replace(s, id=i) for i, s in enumerate(seats)]

    def mesh(self) -> trimesh.Trimesh:
        """The whole room (structure + furniture) as one mesh with vertex colours, world frame."""
        structure = self._colored(self.structure, self.wall_color)
        structure.visual.vertex_colors[self.structure.vertices[:, 2] <= 1e-9, :3] = self.floor_color
        parts = [structure]
        parts += [self._colored(p.mesh, p.color) for p in self.pieces]
        return trimesh.util.concatenate(parts)

    def truth(self, input_name: str, *, labels: np.ndarray | None = None) -> SeatsDocument:
        """The ground-truth seats document (``input_to_world`` = identity, center_input = center).

        Args:
            input_name: the scan file name to record as ``input``.
            labels: (n,) int, piece id per scan point (``ScanPoints.labels``); fills each
                object's ``points``; None leaves them 0.
        """
        counts = np.zeros(len(self.pieces), dtype=np.int64)
        if labels is not None:
            labels = np.asarray(labels, dtype=np.int64).reshape(-1)
            counts = np.bincount(labels[labels >= 0], minlength=len(self.pieces))
        seats = [replace(s, center_input=s.center.copy()) for s in self.seats]
        objects = [SceneObject(id=p.id, kind=p.kind, bbox_min=p.mesh.bounds[0], bbox_max=p.mesh.bounds[1],
                               points=int(counts[p.id])) for p in self.pieces]
        return SeatsDocument(input=input_name, input_to_world=np.eye(4), seats=seats, objects=objects)

    @staticmethod
    def _colored(mesh: trimesh.Trimesh, color) -> trimesh.Trimesh:
        out = mesh.copy()
        rgba = np.append(np.asarray(color, dtype=np.uint8), 255)
        out.visual = trimesh.visual.ColorVisuals(out, vertex_colors=np.tile(rgba, (len(out.vertices), 1)))
        return out


def generate_room(seed: int, realism: str = "easy", *, n_seats: int | None = None,
                  params: LayoutParams = LayoutParams()) -> Room:
    """A procedural room, deterministic for a seed (and realism).

    Args:
        seed: random seed.
        realism: "easy" (one rectangular room, pieces 0.1 m apart, the seed's room as it
            always was) or "hard" (``scenesit.synth.hard``: L-shaped and multi-room plans,
            furniture against walls and each other, bar stools, sectionals, clutter).
        n_seats: number of seating objects of an easy room, 1-6 (a sofa or bench counts
            once and carries 2-3 seats); default drawn in 1-6. Not for hard rooms.
        params: layout parameters of an easy room.

    Returns:
        The room; its pieces never intersect each other or the walls (in hard rooms they touch).

    Raises:
        ValueError: a negative ``seed``, an unknown ``realism`` or ``n_seats`` outside 1-6
            (or given for a hard room).
        RuntimeError: no layout found (does not happen with the default parameters).
    """
    if int(seed) < 0:
        raise ValueError(f"`seed` should be >= 0: got {seed!r}")
    if realism not in REALISMS:
        raise ValueError(f"`realism` should be one of {REALISMS}: got {realism!r}")
    if realism == "hard":
        if n_seats is not None:
            raise ValueError(f"`n_seats` is for easy rooms only: got {n_seats!r} with realism='hard'")
        from scenesit.synth.hard import generate_hard_room

        return generate_hard_room(int(seed))
    if n_seats is not None and not 1 <= int(n_seats) <= 6:
        raise ValueError(f"`n_seats` should be 1-6 seating objects: got {n_seats!r}")
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7)) if n_seats is None else int(n_seats)
    for attempt in range(params.restarts):
        # Bigger rooms for more seats, growing further after failed attempts.
        lo = min(params.size_range[0] + 0.35 * (n - 1) + 0.1 * attempt, params.size_range[1])
        size = rng.uniform(lo, params.size_range[1], 2)
        pieces = _layout(rng, size, n, params)
        if pieces is not None:
            height = float(rng.uniform(*params.wall_height_range))
            floor, wall = (np.array(c[int(rng.integers(len(c)))], np.uint8) for c in (_FLOOR_COLORS, _WALL_COLORS))
            return Room(seed=int(seed), size=size, pieces=pieces, structure=_structure(size, height, params),
                        wall_height=height, floor_color=floor, wall_color=wall)
    raise RuntimeError(f"no room layout found for seed {seed} with {n} seating objects")


# --- layout ------------------------------------------------------------------------------

def _layout(rng: np.random.Generator, size: np.ndarray, n: int, params: LayoutParams) -> list[FurniturePiece] | None:
    """Place n seating objects, then 0-2 tables and 0-2 shelves; None if a seat found no place."""
    kinds = list(rng.choice(_SEATING_KINDS, n))
    if kinds.count("sofa") > 2:  # at most two sofas: they are big
        kinds = [k if k != "sofa" or i < 2 else "chair" for i, k in enumerate(kinds)]
    placed: list[FurniturePiece] = []
    footprints: list[np.ndarray] = []  # (4, 2) corners, grown by gap/2
    approaches: list[np.ndarray] = []
    half = size / 2
    for kind in kinds:
        piece = _place_seating(rng, make_piece(str(kind), rng), len(placed), half, footprints, approaches, params)
        if piece is None:
            return None
        placed.append(piece)
    extras = ["shelf"] * int(rng.integers(0, 3)) + ["table"] * int(rng.integers(0, 3))
    for kind in extras:  # best effort: a room may end up with fewer tables/shelves
        piece = _place_other(rng, make_piece(kind, rng), len(placed), half, footprints, approaches, params)
        if piece is not None:
            placed.append(piece)
    return placed


def _place_seating(rng: np.random.Generator, piece: FurniturePiece, pid: int, half: np.ndarray, footprints: list, approaches: list,
                   params: LayoutParams) -> FurniturePiece | None:
    for _ in range(params.tries_per_piece):
        yaw = float(rng.uniform(-np.pi, np.pi))
        xy = rng.uniform(-half, half)
        if piece.kind in ("stool", "bench") and np.linalg.norm(xy) < params.stool_center_m:
            continue
        moved = _orient_backless(piece.moved(xy, yaw, piece_id=pid))
        rect = _footprint(moved, params.gap_m / 2)
        zones = [_approach(s, params.approach_m) for s in moved.seats]
        if not _inside(rect, half, params.wall_margin_m - params.gap_m / 2):
            continue
        if any(not _inside(z, half, 0.0) for z in zones):
            continue
        if any(_overlap(rect, f) for f in footprints) or any(_overlap(rect, a) for a in approaches):
            continue
        if any(_overlap(z, f) for z in zones for f in footprints):
            continue
        footprints.append(rect)
        approaches.extend(zones)
        return moved
    return None


def _place_other(rng: np.random.Generator, piece: FurniturePiece, pid: int, half: np.ndarray, footprints: list, approaches: list,
                 params: LayoutParams) -> FurniturePiece | None:
    """Shelves stand with their back to a wall; tables anywhere, mostly axis-aligned."""
    depth = piece.footprint[1, 0] - piece.footprint[0, 0]
    for _ in range(params.tries_per_piece):
        if piece.kind == "shelf":
            wall = int(rng.integers(4))  # 0:-X 1:+X 2:-Y 3:+Y; the shelf's back (-X local) to it
            yaw = (0.0, np.pi, np.pi / 2, -np.pi / 2)[wall]
            along = float(rng.uniform(-1, 1))
            off = depth / 2 + params.wall_margin_m + 0.005
            xy = {0: (-half[0] + off, along * half[1]), 1: (half[0] - off, along * half[1]),
                  2: (along * half[0], -half[1] + off), 3: (along * half[0], half[1] - off)}[wall]
        else:
            yaw = float(rng.choice([0.0, np.pi / 2])) if rng.random() < 0.7 else float(rng.uniform(-np.pi, np.pi))
            xy = rng.uniform(-half, half)
        moved = piece.moved(xy, yaw, piece_id=pid)
        rect = _footprint(moved, params.gap_m / 2)
        if not _inside(rect, half, params.wall_margin_m - params.gap_m / 2):
            continue
        if any(_overlap(rect, f) for f in footprints) or any(_overlap(rect, a) for a in approaches):
            continue
        footprints.append(rect)
        return moved
    return None


def _orient_backless(piece: FurniturePiece) -> FurniturePiece:
    """Point the seats of a stool or backless bench toward the room centre (the origin)."""
    if piece.kind == "stool":
        seats = [replace(s, forward=-s.center * np.array([1.0, 1.0, 0.0])) for s in piece.seats]
        return replace(piece, seats=seats)
    if piece.kind == "bench" and not any(s.has_backrest for s in piece.seats):
        center = piece.mesh.bounds.mean(axis=0)
        fwd = piece.seats[0].forward
        if np.dot(fwd[:2], -center[:2]) < 0:
            return replace(piece, seats=[replace(s, forward=-s.forward) for s in piece.seats])
    return piece


def _footprint(piece: FurniturePiece, grow: float) -> np.ndarray:
    """(4, 2) corners of the piece's oriented footprint, grown by ``grow`` metres.

    The mesh's axis-aligned xy box in the frame of its first seat's forward (or of the
    world axes for pieces without seats) hugs any yawed piece tightly.
    """
    fwd = piece.seats[0].forward[:2] if piece.seats else np.array([1.0, 0.0])
    axes = np.array([fwd, [-fwd[1], fwd[0]]])  # rows: local x, local y in world
    local = piece.mesh.vertices[:, :2] @ axes.T
    lo, hi = local.min(axis=0) - grow, local.max(axis=0) + grow
    corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    return corners @ axes


def _approach(seat: Seat, depth: float) -> np.ndarray:
    """(4, 2) corners of the free strip in front of a seat: as wide as the place, ``depth`` deep."""
    f = seat.forward[:2]
    side = np.array([-f[1], f[0]]) * seat.size[0] / 2
    front = seat.center[:2] + f * seat.size[1] / 2
    far = front + f * depth
    return np.array([front - side, front + side, far + side, far - side])


def _inside(corners: np.ndarray, half: np.ndarray, margin: float) -> bool:
    return bool(np.all(np.abs(corners) <= half - margin))


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex quads (4, 2) overlap (separating-axis test)."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        pa, pb = a @ normals.T, b @ normals.T
        if np.any((pa.max(axis=0) < pb.min(axis=0)) | (pb.max(axis=0) < pa.min(axis=0))):
            return False
    return True


def _structure(size: np.ndarray, height: float, params: LayoutParams) -> trimesh.Trimesh:
    """Floor slab (top at z = 0) and four walls around the interior, one watertight mesh."""
    hx, hy, t = size[0] / 2, size[1] / 2, params.wall_thickness
    parts = [box([-hx - t, -hy - t, -params.floor_thickness], [hx + t, hy + t, 0.0]),
             box([-hx - t, -hy - t, -0.01], [-hx, hy + t, height]),
             box([hx, -hy - t, -0.01], [hx + t, hy + t, height]),
             box([-hx - t, -hy - t, -0.01], [hx + t, -hy, height]),
             box([-hx - t, hy, -0.01], [hx + t, hy + t, height])]
    return union(parts)
