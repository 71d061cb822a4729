"""Floor plans of hard generated rooms: L-shaped rooms and flats of 2-3 rooms joined by doorways.

A plan is a set of named axis-aligned free rectangles (the rooms) and the doorways that
join them through interior walls; everything else inside the walls' outline is wall. Plan
frame = world frame: metres, +Z up, floor top at z = 0, the plan's bounding box centred on
the origin. Walls are ``wall_thickness`` thick around every room (so two rooms side by side
share one wall of that thickness); a doorway is a free gap through it, ``door_height`` high
(a lintel above). Rooms of an L-shaped open plan overlap: their union is the free floor.

Styles (``draw_plan``):

- ``single``: one rectangular room, 4 walls.
- ``l_shape``: one open L-shaped room (living + kitchen), 6 walls.
- ``two_rooms``: a rectangle split by an interior wall with a doorway (living | kitchen or
  bedroom), 8 wall faces.
- ``flat``: a living room, a kitchen and a bedroom in a row of doorways (living - kitchen -
  bedroom), the bedroom narrower so the outline is L-shaped: 12 wall faces or more.

``rooms`` are in walking order: a path can go from each room to the next through a door.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import trimesh

from scenesit.synth.solids import box

PLAN_STYLES: tuple[str, ...] = ("single", "l_shape", "two_rooms", "flat")
"""Floor plan styles of hard rooms."""
_SAMPLE_M = 0.04
"""Sample spacing of ``FloorPlan.free``'s margin test, metres."""


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle of floor.

    Attributes:
        lo, hi: (2,) float64, world frame, metres: min and max corners.
        name: the room's use (living, kitchen, bedroom) or "door".
    """

    lo: tuple[float, float]
    hi: tuple[float, float]
    name: str = ""

    @property
    def size(self) -> np.ndarray:
        """(2,) float64, metres."""
        return np.subtract(self.hi, self.lo)

    @property
    def center(self) -> np.ndarray:
        """(2,) float64, world frame, metres."""
        return (np.asarray(self.lo) + np.asarray(self.hi)) / 2

    def contains(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(n,) bool: points (n, 2) at least ``margin`` metres inside (negative: outside allowed)."""
        xy = np.atleast_2d(xy)
        return np.all((xy >= np.add(self.lo, margin)) & (xy <= np.subtract(self.hi, margin)), axis=1)


@dataclass
class FloorPlan:
    """The free floor of a hard room.

    Attributes:
        style: one of ``PLAN_STYLES``.
        rooms: free rectangles in walking order, each named by its use.
        doors: free rectangles through interior walls; ``doors[i]`` joins ``rooms[i]`` and
            ``rooms[i + 1]`` (empty for single and L-shaped plans).
        wall_thickness: metres.
        door_height: doorway height, metres.
    """

    style: str
    rooms: list[Rect]
    doors: list[Rect] = field(default_factory=list)
    wall_thickness: float = 0.1
    door_height: float = 2.05

    @property
    def bounds(self) -> np.ndarray:
        """(2, 2) float64 [[xmin, ymin], [xmax, ymax]] of the free floor, metres."""
        lo = np.min([r.lo for r in self.rooms], axis=0)
        hi = np.max([r.hi for r in self.rooms], axis=0)
        return np.array([lo, hi])

    def free(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """(n,) bool: points (n, 2) on the free floor (rooms and doors), at least ``margin`` metres from walls.

        A positive margin asks for the square of half side ``margin`` around the point to be
        free: its centre and its outline, sampled every ``_SAMPLE_M`` (less than a wall is
        thick, so no wall crossing the square slips between two samples; walls run on to a
        room's corners, so none ends inside the square). Zero or negative margins are tested
        against each rectangle alone.
        """
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        rects = self.rooms + self.doors
        if margin <= 0:
            out = np.zeros(len(xy), dtype=bool)
            for r in rects:
                out |= r.contains(xy, margin)
            return out
        k = max(2, int(np.ceil(2 * margin / min(_SAMPLE_M, self.wall_thickness / 2))) + 1)
        t = np.linspace(-margin, margin, k)
        ring = np.unique(np.concatenate([np.column_stack([t, np.full(k, s)]) for s in (-margin, margin)]
                                        + [np.column_stack([np.full(k, s), t]) for s in (-margin, margin)]
                                        + [np.zeros((1, 2))]), axis=0)
        lo = np.array([r.lo for r in rects])[None]  # (1, R, 2)
        hi = np.array([r.hi for r in rects])[None]
        alive = np.arange(len(xy))  # points not yet found near a wall
        for offset in ring:
            p = (xy[alive] + offset)[:, None, :]
            alive = alive[np.any(np.all((p >= lo) & (p <= hi), axis=2), axis=1)]
        out = np.zeros(len(xy), dtype=bool)
        out[alive] = True
        return out

    def structure(self, height: float, floor_thickness: float = 0.1) -> trimesh.Trimesh:
        """Floor slab (top at z = 0) under the rooms and their walls, and the walls, one watertight mesh.

        Args:
            height: wall height, metres.
            floor_thickness: slab thickness below z = 0, metres.
        """
        import manifold3d

        from scenesit.synth.solids import union

        t = self.wall_thickness
        add = manifold3d.OpType.Add
        grown = [(np.subtract(r.lo, t), np.add(r.hi, t)) for r in self.rooms]
        slab = [box([lo[0], lo[1], -floor_thickness], [hi[0], hi[1], 0.0]) for lo, hi in grown]
        walls = manifold3d.Manifold.batch_boolean([box([lo[0], lo[1], -0.01], [hi[0], hi[1], height])
                                                  for lo, hi in grown], add)
        holes = [box([r.lo[0], r.lo[1], 0.0], [r.hi[0], r.hi[1], height + 1.0]) for r in self.rooms]
        holes += [box([d.lo[0], d.lo[1], 0.0], [d.hi[0], d.hi[1], self.door_height]) for d in self.doors]
        walls = walls - manifold3d.Manifold.batch_boolean(holes, add)
        return union(slab + [walls])


def draw_plan(rng: np.random.Generator, style: str | None = None, *, wall_thickness: float = 0.1) -> FloorPlan:
    """A random floor plan, centred on the origin.

    Args:
        rng: the random source.
        style: one of ``PLAN_STYLES``; default drawn (single 15 %, l_shape 30 %, two_rooms 30 %,
            flat 25 %).
        wall_thickness: metres.

    Raises:
        ValueError: unknown style.
    """
    if style is None:
        style = str(rng.choice(PLAN_STYLES, p=[0.15, 0.3, 0.3, 0.25]))
    if style not in PLAN_STYLES:
        raise ValueError(f"`style` should be one of {PLAN_STYLES}: got {style!r}")
    t = wall_thickness
    u = lambda a, b: float(rng.uniform(a, b))  # noqa: E731
    door_w = u(0.85, 1.0)
    if style == "single":
        rooms, doors = [Rect((0.0, 0.0), (u(4.0, 6.5), u(3.6, 5.5)), "living")], []
    elif style == "l_shape":
        w, d = u(6.0, 8.5), u(5.0, 7.5)
        ym = d * u(0.45, 0.6)  # the living strip [0, w] x [0, ym], the kitchen leg [0, xm] x [ym - 0.01, d]
        xm = w * u(0.4, 0.6)
        rooms, doors = [Rect((0.0, 0.0), (w, ym), "living"), Rect((0.0, ym - 0.01), (xm, d), "kitchen")], []
    elif style == "two_rooms":
        w, d = u(7.0, 9.5), u(3.8, 5.5)
        xm = w * u(0.5, 0.6)
        other = str(rng.choice(["kitchen", "bedroom"]))
        yd = u(0.3, d - door_w - 0.3)
        rooms = [Rect((0.0, 0.0), (xm - t / 2, d), "living"), Rect((xm + t / 2, 0.0), (w, d), other)]
        doors = [Rect((xm - t / 2 - 0.01, yd), (xm + t / 2 + 0.01, yd + door_w), "door")]
    else:  # flat: living | kitchen below bedroom, the bedroom shorter than the kitchen along x
        w, d = u(8.0, 10.0), u(6.5, 8.5)
        xm, ym = w * u(0.45, 0.55), d * u(0.45, 0.55)
        notch = (w - xm) * u(0.2, 0.35)
        rooms = [Rect((0.0, 0.0), (xm - t / 2, d), "living"), Rect((xm + t / 2, 0.0), (w, ym - t / 2), "kitchen"),
                 Rect((xm + t / 2, ym + t / 2), (w - notch, d), "bedroom")]
        yd = u(0.3, ym - t / 2 - door_w - 0.3)
        xd = u(xm + t / 2 + 0.3, w - notch - door_w - 0.3)
        doors = [Rect((xm - t / 2 - 0.01, yd), (xm + t / 2 + 0.01, yd + door_w), "door"),
                 Rect((xd, ym - t / 2 - 0.01), (xd + door_w, ym + t / 2 + 0.01), "door")]
    plan = FloorPlan(style=style, rooms=rooms, doors=doors, wall_thickness=t)
    shift = -plan.bounds.mean(axis=0)
    move = lambda r: Rect(tuple(np.add(r.lo, shift)), tuple(np.add(r.hi, shift)), r.name)  # noqa: E731
    return FloorPlan(style=style, rooms=[move(r) for r in rooms], doors=[move(d) for d in doors], wall_thickness=t)
