"""Furniture of hard rooms: bar stools, counters, L-shaped sectionals, beds, side tables, desks, clutter.

Same frame and conventions as ``scenesit.synth.furniture`` (built at the origin, footprint
centred, forward = +X, backrest on the -X side; counters, beds and nightstands have their
back on -X, to stand against a wall). Seat conventions added here:

- Bar stools (kind ``stool``, tag ``bar_stool``): seat top 0.65-0.85 m, a footrest; backless
  or with a low backrest. At a counter they face it (the room sets ``forward``, see
  ``scenesit.synth.hard``); the backrest, when there is one, is behind that direction.
- L-shaped sectional (kind ``sofa``, tags ``sectional``): a long part whose backrest runs
  along -X, facing +X, and a short part (chaise) along +X at its -Y end whose backrest runs
  along -Y, facing +Y. The long part's places run from the corner to its arm, one per about
  0.55 m (``conventions.n_places``); the first is the corner place (tag
  ``sectional_corner``): it faces +X like the long part, with a backrest behind it and the
  short part's backrest beside it. The short part's places start where the corner square
  ends. So every straight part gets its places and the corner square counts once.
- Beds (kind ``bed``) and counters (kind ``counter``) are objects without seats: a bed is a
  place to lie, and the benchmark counts a seat found on it as neither right nor wrong
  (``benchmarks/bench_seats.py``). Side tables and nightstands are ``table`` objects,
  0.50-0.65 m high, always with something (a lamp, books) on top; so are TV stands (low
  cabinets 0.40-0.60 m high, a TV on top).
- Clutter (kind ``other``): cushions, books, cups, bowls, boxes, lamps, laptops, vases,
  each its own object resting on a seat, a table, a counter or a bed.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from scenesit.conventions import n_places
from scenesit.synth.furniture import ARM_HEIGHT_RANGE, FurniturePiece, _legs, _piece, _seat
from scenesit.synth.solids import box, cylinder

BAR_STOOL_HEIGHT_RANGE = (0.65, 0.85)
"""Bar stool seat top height range, metres (0.65-0.80 mostly, up to 0.85 at bar-height counters)."""
CLUTTER_KINDS: tuple[str, ...] = ("book", "cup", "bowl", "box", "laptop", "vase", "lamp")
"""Small objects ``make_clutter`` builds (besides ``cushion``)."""


def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(rng.uniform(lo, hi))


def make_bar_stool(rng: np.random.Generator, *, seat_height: float | None = None,
                   backrest: bool | None = None) -> FurniturePiece:
    """A bar stool at the origin (seat centred, backrest if any on -X, forward +X).

    Args:
        rng: the random source.
        seat_height: seat top height, metres, 0.60-0.90; default 0.65-0.80.
        backrest: whether it has a low backrest; default drawn (40 %).

    Raises:
        ValueError: a seat height outside 0.60-0.90 m.
    """
    h = _u(rng, 0.65, 0.80) if seat_height is None else float(seat_height)
    if not 0.60 <= h <= 0.90:
        raise ValueError(f"`seat_height` of a bar stool should be 0.60-0.90 m: got {seat_height!r}")
    back = bool(rng.random() < 0.4) if backrest is None else bool(backrest)
    r, ts = _u(rng, 0.17, 0.21), _u(rng, 0.04, 0.07)
    parts = [cylinder(0, 0, h - ts, h, r)]
    foot_z = _u(rng, 0.25, 0.35)
    if rng.random() < 0.5:  # four legs and a footrest ring
        leg_r, ring = _u(rng, 0.012, 0.018), r * 0.8
        for a in np.arange(4) * np.pi / 2 + np.pi / 4:
            parts.append(cylinder(ring * np.cos(a), ring * np.sin(a), 0.0, h - ts + 0.005, leg_r))
        parts.append(cylinder(0, 0, foot_z, foot_z + 0.02, ring + 0.015) - cylinder(0, 0, foot_z - 0.01, foot_z + 0.03, ring - 0.015))
        style = "bar_stool_legs"
    else:  # pedestal, base disc, footrest disc
        parts += [cylinder(0, 0, 0.0, h - ts + 0.005, _u(rng, 0.03, 0.045)), cylinder(0, 0, 0.0, 0.02, r * _u(rng, 0.95, 1.15)),
                  cylinder(0, 0, foot_z, foot_z + 0.02, _u(rng, 0.13, 0.17))]
        style = "bar_stool_pedestal"
    if back:
        parts.append(box([-0.85 * r, -0.6 * r, h - 0.01], [-0.85 * r + 0.03, 0.6 * r, h + _u(rng, 0.22, 0.35)]))
        seat = _seat("stool", 0.015, 0.0, h, 1.6 * r, 2 * r - 0.03, True)
        style += "_back"
    else:
        seat = _seat("stool", 0.0, 0.0, h, 2 * r, 2 * r, False)
    seat = replace(seat, tags=("bar_stool",))
    piece = _piece("stool", style, parts, [seat], rng, str(rng.choice(["metal", "wood", "fabric"])))
    # _piece centres the footprint; a stool's seat is the footprint centre (backless) or near it.
    return piece


def make_counter(rng: np.random.Generator, length: float, *, height: float, overhang: float = 0.0,
                 depth: float | None = None) -> FurniturePiece:
    """A kitchen counter (cabinets with a top), back on -X, front on +X, at the origin.

    Args:
        rng: the random source.
        length: along Y, metres.
        height: top surface height, metres.
        overhang: how far the top reaches past the cabinet front (+X), metres (a breakfast bar).
        depth: cabinet depth, metres (default 0.55-0.65).

    Returns:
        Kind ``counter``; style "bar" with an overhang, else "cabinets". The cabinet front is at
        ``footprint[1, 0] - overhang``.
    """
    d = _u(rng, 0.55, 0.65) if depth is None else float(depth)
    tt = _u(rng, 0.03, 0.045)
    kick = _u(rng, 0.06, 0.09)
    parts = [box([-d / 2, -length / 2, 0.0], [d / 2 - kick, length / 2, 0.1]),  # recessed plinth
             box([-d / 2, -length / 2, 0.1], [d / 2, length / 2, height - tt + 0.005]),
             box([-d / 2, -length / 2, height - tt], [d / 2 + overhang, length / 2, height])]
    return _piece("counter", "bar" if overhang > 0 else "cabinets", parts, [], rng, str(rng.choice(["white", "wood"])))


def make_sectional(rng: np.random.Generator, *, seat_height: float | None = None) -> FurniturePiece:
    """An L-shaped sectional sofa at the origin (long part faces +X, chaise at -Y faces +Y).

    Args:
        rng: the random source.
        seat_height: seat top height, metres; default 0.40-0.48.
    """
    h = _u(rng, 0.40, 0.48) if seat_height is None else float(seat_height)
    depth, bt, aw = _u(rng, 0.85, 0.98), _u(rng, 0.15, 0.25), _u(rng, 0.12, 0.22)
    cushion, feet = _u(rng, 0.08, 0.15), _u(rng, 0.04, 0.09)
    long_len = float(rng.choice([2, 3, 4])) * _u(rng, 0.55, 0.60) + bt + aw  # along Y, from the corner
    short_len = depth + float(rng.choice([1, 2])) * _u(rng, 0.55, 0.62) + aw  # along X, from the corner
    arm_top = max(_u(rng, *ARM_HEIGHT_RANGE), h + 0.12)
    back_top = _u(rng, 0.75, 0.92)
    base_top = h - cushion + 0.005
    parts = [box([0, 0, feet], [depth, long_len, base_top]), box([0, 0, feet], [short_len, depth, base_top])]
    parts += _legs(rng, depth / 2, long_len / 2, feet + 0.005, inset=0.03)  # legs sit under the base
    parts = parts[:2] + [leg.translate([depth / 2, long_len / 2, 0]) for leg in parts[2:]]
    parts += [box([0, 0, feet], [bt, long_len, back_top]), box([0, 0, feet], [short_len, bt, back_top]),
              box([0, long_len - aw, feet], [depth, long_len, arm_top]),
              box([short_len - aw, 0, feet], [short_len, depth, arm_top])]
    gap = 0.01
    parts.append(box([bt - 0.005, bt - 0.005, h - cushion], [depth, long_len - aw, h]))  # long cushion incl. corner
    parts.append(box([depth + gap, bt - 0.005, h - cushion], [short_len - aw, depth, h]))  # chaise cushion
    seats = []
    long_w = long_len - aw - bt
    n = n_places(long_w)
    for i in range(n):
        tags = ("sectional", "sectional_corner") if i == 0 else ("sectional",)
        s = _seat("sofa", (bt + depth) / 2, bt + (i + 0.5) * long_w / n, h, long_w / n, depth - bt, True, i)
        seats.append(replace(s, tags=tags))
    short_w = short_len - aw - depth - gap
    m = n_places(short_w)
    for j in range(m):
        s = _seat("sofa", depth + gap + (j + 0.5) * short_w / m, (bt + depth) / 2, h, short_w / m, depth - bt, True, n + j)
        seats.append(replace(s, forward=np.array([0.0, 1.0, 0.0]), tags=("sectional",)))
    return _piece("sofa", "sectional", parts, seats, rng, "fabric")


def make_bed(rng: np.random.Generator) -> FurniturePiece:
    """A bed, headboard on -X, at the origin: frame, mattress, pillows; no seats (kind ``bed``)."""
    length, width = _u(rng, 1.95, 2.1), float(rng.choice([_u(rng, 0.9, 1.0), _u(rng, 1.4, 1.8)]))
    frame_top, top = _u(rng, 0.25, 0.35), _u(rng, 0.48, 0.62)
    head = _u(rng, 0.9, 1.2)
    parts = [box([0, -width / 2, 0.05], [length, width / 2, frame_top]),
             box([0.02, -width / 2 + 0.02, frame_top - 0.01], [length - 0.02, width / 2 - 0.02, top]),
             box([0, -width / 2, 0.0], [0.06, width / 2, head])]
    parts += [leg.translate([length / 2, 0, 0]) for leg in _legs(rng, length / 2, width / 2, 0.055, inset=0.02)]
    n_pillows = 1 if width < 1.2 else 2
    pw = (width - 0.15) / n_pillows
    for i in range(n_pillows):
        y0 = -width / 2 + 0.07 + i * pw
        parts.append(box([0.08, y0 + 0.02, top - 0.01], [0.08 + _u(rng, 0.35, 0.45), y0 + pw - 0.02, top + _u(rng, 0.1, 0.15)]))
    if rng.random() < 0.6:  # a folded blanket over the foot end
        parts.append(box([length * _u(rng, 0.55, 0.7), -width / 2 + 0.01, top - 0.01], [length - 0.01, width / 2 - 0.01, top + 0.04]))
    return _piece("bed", "bed", parts, [], rng, str(rng.choice(["white", "fabric"])))


def make_side_table(rng: np.random.Generator, *, nightstand: bool = False) -> FurniturePiece:
    """A side table (four legs or a round pedestal) or a nightstand (a small cabinet), kind ``table``.

    Tops 0.50-0.65 m high, 0.38-0.55 m across: seat-sized, so something always stands on them.
    """
    h = _u(rng, 0.50, 0.65)
    if nightstand:
        w, d = _u(rng, 0.40, 0.55), _u(rng, 0.35, 0.45)
        return _piece("table", "nightstand", [box([-d / 2, -w / 2, 0.0], [d / 2, w / 2, h])], [], rng, "wood")
    s, tt = _u(rng, 0.38, 0.55), _u(rng, 0.02, 0.04)
    if rng.random() < 0.4:
        parts = [cylinder(0, 0, h - tt, h, s / 2), cylinder(0, 0, 0, h - tt + 0.005, 0.025), cylinder(0, 0, 0, 0.02, s * 0.35)]
        return _piece("table", "side_round", parts, [], rng, str(rng.choice(["wood", "white", "metal"])))
    parts = [box([-s / 2, -s / 2, h - tt], [s / 2, s / 2, h])] + _legs(rng, s / 2, s / 2, h - tt + 0.005)
    return _piece("table", "side", parts, [], rng, str(rng.choice(["wood", "white"])))


def make_tv_stand(rng: np.random.Generator) -> FurniturePiece:
    """A low TV cabinet (kind ``table``, style "tv_stand"), back on -X: 1.0-1.8 m long, 0.40-0.60 m high."""
    L, d, h = _u(rng, 1.0, 1.8), _u(rng, 0.35, 0.45), _u(rng, 0.40, 0.60)
    parts = [box([-d / 2, -L / 2, 0.05], [d / 2, L / 2, h])]
    parts += [leg.translate([0, 0, 0]) for leg in _legs(rng, d / 2, L / 2, 0.055, inset=0.02)]
    return _piece("table", "tv_stand", parts, [], rng, str(rng.choice(["wood", "white"])))


def make_dining_table(rng: np.random.Generator, *, length: float | None = None, width: float | None = None,
                      style: str = "dining") -> FurniturePiece:
    """A rectangular table (dining table or desk), long axis X, legs inset 0.04 m at the corners.

    Top 0.72-0.78 m high and 0.025-0.045 m thick; legs at most 0.025 m in radius, so a chair
    fits between them when it is at least 0.1 m from each end.
    """
    L = _u(rng, 1.0, 1.8) if length is None else float(length)
    W = _u(rng, 0.78, 0.95) if width is None else float(width)
    h, tt = _u(rng, 0.72, 0.78), _u(rng, 0.025, 0.045)
    parts = [box([-L / 2, -W / 2, h - tt], [L / 2, W / 2, h])] + _legs(rng, L / 2, W / 2, h - tt + 0.005, inset=0.04)
    return _piece("table", style, parts, [], rng, str(rng.choice(["wood", "white"])))


def make_clutter(kind: str, rng: np.random.Generator, *, z0: float = 0.0) -> FurniturePiece:
    """A small object (kind ``other``) centred on the origin, resting at height ``z0`` metres.

    Args:
        kind: ``cushion`` (a box standing up, 0.12-0.16 m thick along X), ``tv`` (a flat screen
            on a foot, facing +X) or one of ``CLUTTER_KINDS``.
        rng: the random source.
        z0: height of its underside, metres (the top it rests on, plus a millimetre).

    Raises:
        ValueError: unknown kind.
    """
    if kind == "cushion":
        t, w, h = _u(rng, 0.12, 0.16), _u(rng, 0.35, 0.45), _u(rng, 0.30, 0.40)
        parts, material = [box([-t / 2, -w / 2, z0], [t / 2, w / 2, z0 + h])], "fabric"
    elif kind == "book":
        parts, material = [box([-0.1, -0.07, z0], [0.1, 0.07, z0 + _u(rng, 0.02, 0.06)])], "fabric"
    elif kind == "cup":
        parts, material = [cylinder(0, 0, z0, z0 + _u(rng, 0.08, 0.12), _u(rng, 0.035, 0.045))], "white"
    elif kind == "bowl":
        parts, material = [cylinder(0, 0, z0, z0 + _u(rng, 0.05, 0.08), _u(rng, 0.08, 0.13))], "white"
    elif kind == "box":
        a, b = _u(rng, 0.12, 0.3), _u(rng, 0.1, 0.25)
        parts, material = [box([-a / 2, -b / 2, z0], [a / 2, b / 2, z0 + _u(rng, 0.08, 0.25)])], "wood"
    elif kind == "laptop":
        parts, material = [box([-0.16, -0.12, z0], [0.16, 0.12, z0 + 0.02])], "metal"
    elif kind == "vase":
        parts, material = [cylinder(0, 0, z0, z0 + _u(rng, 0.2, 0.35), _u(rng, 0.05, 0.08))], "white"
    elif kind == "tv":  # a flat screen on a foot, its face toward +X
        w, h = _u(rng, 0.9, 1.3), _u(rng, 0.5, 0.75)
        parts = [box([-0.1, -0.15, z0], [0.1, 0.15, z0 + 0.02]), box([-0.02, -0.03, z0], [0.02, 0.03, z0 + 0.1]),
                 box([-0.03, -w / 2, z0 + 0.08], [0.03, w / 2, z0 + 0.08 + h])]
        material = "metal"
    elif kind == "lamp":
        stem = _u(rng, 0.25, 0.4)
        parts = [cylinder(0, 0, z0, z0 + 0.02, 0.08), cylinder(0, 0, z0, z0 + stem, 0.012),
                 cylinder(0, 0, z0 + stem - 0.02, z0 + stem + _u(rng, 0.15, 0.22), _u(rng, 0.1, 0.14))]
        material = "white"
    else:
        raise ValueError(f"`kind` should be 'cushion', 'tv' or one of {CLUTTER_KINDS}: got {kind!r}")
    piece = _piece("other", kind, parts, [], rng, material)
    if kind in ("book", "box", "cushion"):
        piece.color = np.clip(piece.color.astype(int) + rng.integers(-40, 40, 3), 0, 255).astype(np.uint8)
    return piece
