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


def make_room(seed: int, out: str | os.PathLike, *, n_points: int = 300_000) -> Path:
    """Generate a room, scan it, and write ``out/scan.ply``, ``out/room.ply``, ``out/truth.json``
    and ``out/README.md`` (how it was made and what is in it).

    The folder is written whole or not at all (``atomic_dir``); an existing one is replaced.
    The scan uses ``np.random.default_rng(seed)`` after the room, so a seed gives the same files.

    Args:
        seed: room and scan seed.
        out: output folder.
        n_points: scan points.

    Returns:
        The output folder.

    Raises:
        InputError: ``out`` cannot be created (e.g. a parent is a file), a negative seed, or
            ``n_points`` out of range.
    """
    out = Path(out)
    if int(seed) < 0:
        raise InputError(f"the room seed should be >= 0: got {seed}")
    if not 1_000 <= int(n_points) <= 5_000_000:
        raise InputError(f"the number of scan points should be 1,000-5,000,000: got {n_points}")
    room = generate_room(seed)
    scan = scan_room(room, np.random.default_rng([int(seed), 1]), n_points=n_points)
    try:
        with atomic_dir(out) as tmp:
            write_scan_ply(tmp / "scan.ply", scan.points, scan.colors)
            room.mesh().export(tmp / "room.ply", file_type="ply", encoding="binary")
            room.truth("scan.ply", labels=scan.labels).save(tmp / "truth.json")
            (tmp / "README.md").write_text(_readme(room, seed, n_points, out))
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
