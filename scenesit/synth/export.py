"""Files of a procedural room: the scan as binary PLY, and the ``make-room`` folder."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from scenesit.atomic import atomic_dir, atomic_path
from scenesit.errors import InputError
from scenesit.synth.rooms import generate_room
from scenesit.synth.scanner import scan_room


def write_scan_ply(path: str | os.PathLike, points: np.ndarray, colors: np.ndarray | None = None) -> None:
    """Write points (and colours) to a binary little-endian PLY file, atomically.

    Args:
        path: output file.
        points: (n, 3) float, any frame; stored as float32.
        colors: (n, 3) uint8 RGB, or None.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if colors is not None:
        colors = np.asarray(colors).reshape(-1, 3)
        if len(colors) != len(points):
            raise ValueError(f"`colors` should have one row per point: got {len(colors)} for {len(points)}")
        fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    data = np.empty(len(points), dtype=fields)
    for i, name in enumerate("xyz"):
        data[name] = points[:, i]
    if colors is not None:
        for i, name in enumerate(("red", "green", "blue")):
            data[name] = colors[:, i]
    props = "".join(f"property {'float' if t == '<f4' else 'uchar'} {n}\n" for n, t in fields)
    header = f"ply\nformat binary_little_endian 1.0\nelement vertex {len(points)}\n{props}end_header\n"
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(header.encode("ascii"))
            f.write(data.tobytes())


def make_room(seed: int, out: str | os.PathLike, *, n_points: int = 300_000, realism: str = "easy") -> Path:
    """Generate a room, scan it, and write ``out/scan.ply``, ``out/room.ply``, ``out/truth.json``
    and ``out/README.md`` (how it was made and what is in it).

    The folder is written whole or not at all (``atomic_dir``); an existing one is replaced.
    The scan uses ``np.random.default_rng([seed, 1])`` after the room, so a seed gives the same files.

    Args:
        seed: room and scan seed.
        out: output folder.
        n_points: scan points.
        realism: "easy" (one rectangular room, panoramic viewpoints; the same files as
            before this option existed) or "hard" (``generate_room(seed, "hard")``, scanned
            along one walking path).

    Returns:
        The output folder.

    Raises:
        InputError: ``out`` cannot be created (e.g. a parent is a file), a negative seed,
            ``n_points`` out of range or an unknown ``realism``.
    """
    from scenesit.synth.rooms import REALISMS

    out = Path(out)
    if int(seed) < 0:
        raise InputError(f"the room seed should be >= 0: got {seed}")
    if not 1_000 <= int(n_points) <= 5_000_000:
        raise InputError(f"the number of scan points should be 1,000-5,000,000: got {n_points}")
    if realism not in REALISMS:
        raise InputError(f"the realism should be one of {', '.join(REALISMS)}: got {realism!r}")
    room = generate_room(seed, realism)
    scan = scan_room(room, np.random.default_rng([int(seed), 1]), n_points=n_points)
    try:
        with atomic_dir(out) as tmp:
            write_scan_ply(tmp / "scan.ply", scan.points, scan.colors)
            room.mesh().export(tmp / "room.ply", file_type="ply", encoding="binary")
            room.truth("scan.ply", labels=scan.labels).save(tmp / "truth.json")
            readme = _readme(room, seed, n_points, out) if realism == "easy" else _readme_hard(room, scan, seed, n_points, out)
            (tmp / "README.md").write_text(readme)
    except OSError as exc:
        raise InputError(f"cannot write the room folder {out}: {exc.strerror or exc}") from exc
    return out


def _readme(room, seed: int, n_points: int, out: Path) -> str:
    """The folder's README: the command that makes it again, and what the room holds."""
    furniture = ", ".join(f"{p.id}: {p.kind} `{p.style}`" + (f" ({len(p.seats)} places)" if len(p.seats) > 1 else "")
                          for p in room.pieces)
    points = "" if n_points == 300_000 else f" --points {n_points}"
    return "\n".join([
        f"# {out.name}", "",
        f"Made with `scenesit make-room --seed {seed}{points} --out {out}` (procedural room, simulated scan).", "",
        f"- Room: {room.size[0]:.2f} m x {room.size[1]:.2f} m, walls {room.wall_height:.2f} m, no ceiling.",
        f"- Furniture (by object id): {furniture}.",
        f"- Seats: {len(room.seats)} (truth.json, seats JSON schema; input_to_world = identity).",
        f"- scan.ply: {n_points:,} points, binary little-endian PLY, float32 xyz + uchar rgb, world frame "
        "(Z up, floor z = 0, metres). Panoramic viewpoints 1.2-1.7 m high, one in front of each seating "
        "object and the rest spread over the free floor, as a person walks around the furniture while scanning.",
        "- room.ply: the clean room mesh with vertex colours.", ""])


def _readme_hard(room, scan, seed: int, n_points: int, out: Path) -> str:
    """The README of a hard room's folder: the command, the plan, the furniture, the seats by tag, the scan."""
    from collections import Counter

    points = "" if n_points == 300_000 else f" --points {n_points}"
    plan = room.plan
    rooms = ", ".join(f"{r.name} {r.size[0]:.1f} x {r.size[1]:.1f} m" for r in plan.rooms)
    furniture = ", ".join(f"{p.id}: {p.kind} `{p.style}`" + (f" ({len(p.seats)} places)" if len(p.seats) > 1 else "")
                          for p in room.pieces if p.kind != "other")
    clutter = Counter(p.style for p in room.pieces if p.kind == "other")
    tags = Counter(t for s in room.seats for t in s.tags)
    path = np.linalg.norm(np.diff(scan.viewpoints[:, :2], axis=0), axis=1).sum()
    return "\n".join([
        f"# {out.name}", "",
        f"Made with `scenesit make-room --seed {seed} --realism hard{points} --out {out}` (procedural hard room, "
        "simulated walking scan).", "",
        f"- Plan: `{plan.style}`, {len(plan.rooms)} room(s) ({rooms}), {len(plan.doors)} doorway(s); bounding box "
        f"{room.size[0]:.2f} m x {room.size[1]:.2f} m, walls {room.wall_height:.2f} m, no ceiling.",
        f"- Furniture (by object id): {furniture}.",
        "- Small objects (kind `other`, each its own object): "
        + (", ".join(f"{n} {k}" for k, n in sorted(clutter.items())) or "none") + ".",
        f"- Seats: {len(room.seats)} (truth.json, seats JSON schema; input_to_world = identity). Tags: "
        + (", ".join(f"{k} {n}" for k, n in sorted(tags.items())) or "none")
        + " (see `scenesit.schema.Seat.tags`). Beds and counters are objects, not seats.",
        f"- scan.ply: {n_points:,} points, binary little-endian PLY, float32 xyz + uchar rgb, world frame "
        f"(Z up, floor z = 0, metres). {len(scan.viewpoints)} viewpoints 1.2-1.7 m high along one walking path "
        f"({path:.1f} m) through the rooms in turn, each seeing an 87 x 70 degree field of view up to 5 m, "
        "aimed at nearby furniture or along the walk: seats are seen from wherever the path passes.",
        "- room.ply: the clean room mesh with vertex colours.", ""])
