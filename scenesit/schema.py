"""The typed values stages exchange, and their JSON / npz forms (see DESIGN.md).

``SeatsDocument`` is the seats JSON schema (``detect-seats --json``, ``seats.json``,
``truth.json``); ``Trajectory`` is ``RUN/trajectory.npz``.
"""
from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenesit.atomic import atomic_path, write_text
from scenesit.conventions import SEAT_KINDS
from scenesit.errors import InputError


_NUMBER_LIST = re.compile(r"\[\s+([-+0-9.eE,\s]+?)\s+\]")
"""A JSON list of numbers spread over lines by ``indent``."""
_TAG_LIST = re.compile(r'"tags": \[\s+((?:"[A-Za-z0-9_]+",?\s+)+)\]')
"""A seat's ``tags`` list spread over lines by ``indent``."""


def _vec(values, n: int, name: str) -> np.ndarray:
    arr = np.asarray(values, dtype=np.float64).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InputError(f"`{name}` should be {n} finite numbers: got {values!r}")
    return arr


@dataclass
class Seat:
    """One place where a person can sit.

    Attributes:
        id: seat index within its document.
        object_id: id of the ``SceneObject`` the seat belongs to.
        kind: one of ``conventions.SEAT_KINDS``.
        center: (3,) float64, world frame, metres: where a seated pelvis rests on the surface.
        forward: (3,) float64, world frame, unit, horizontal: the direction a seated person faces.
        size: (2,) float64, metres: (width, depth) of the place.
        height: seat surface height above the floor, metres.
        has_backrest: whether a backrest stands behind the place.
        confidence: detector confidence in [0, 1] (1 for ground truth): how completely the seat
            was seen. A seat whose surface was seen whole scores 0.5 + 0.5 x the share of its
            rectangle that holds points (times its smallest seen side / 0.30 m when smaller);
            a seat guessed from partial evidence (a backrest over a strip of seat, the rest
            hidden, e.g. under a table: its depth assumed 0.40 m) scores 0.35. Consumers may
            skip seats below 0.5 when only sure ones are wanted.
        center_input: (3,) float64, the center in the input's own frame (None if unknown).
        tags: optional details of the place, for benchmarks that report categories apart
            (written to JSON only when non-empty; detectors may leave it empty). Ground truth
            of generated rooms (``scenesit.synth``, ``realism="hard"``) uses: ``bar_stool``
            (a high stool at a counter, seat 0.65-0.85 m), ``under_counter`` (its seat partly
            under the counter top), ``under_table`` (a chair pushed in, seat partly under a
            table top), ``sectional`` (a place of an L-shaped sectional sofa),
            ``sectional_corner`` (its corner place, backrest behind and beside),
            ``against_wall`` / ``in_corner`` (the piece touches one / two walls),
            ``touching`` (the piece touches or tucks under another piece), ``cushion`` (a
            cushion or small object lies on the place, off its center).
    """

    id: int
    object_id: int
    kind: str
    center: np.ndarray
    forward: np.ndarray
    size: np.ndarray
    height: float
    has_backrest: bool
    confidence: float = 1.0
    center_input: np.ndarray | None = None
    tags: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        self.tags = tuple(str(t) for t in self.tags)
        if self.kind not in SEAT_KINDS:
            raise InputError(f"seat `kind` should be one of {SEAT_KINDS}: got {self.kind!r}")
        self.center = _vec(self.center, 3, "center")
        fwd = _vec(self.forward, 3, "forward")
        fwd[2] = 0.0
        norm = np.linalg.norm(fwd)
        if norm < 1e-9:
            raise InputError(f"seat `forward` should be a horizontal direction: got {self.forward!r}")
        self.forward = fwd / norm
        self.size = _vec(self.size, 2, "size")
        if self.center_input is not None:
            self.center_input = _vec(self.center_input, 3, "center_input")

    @property
    def yaw(self) -> float:
        """Heading of ``forward`` about +Z, radians."""
        return float(np.arctan2(self.forward[1], self.forward[0]))

    def to_json(self) -> dict:
        """The seat as a JSON-ready dict (seats JSON schema)."""
        center_input = self.center if self.center_input is None else self.center_input
        out = {
            "id": int(self.id), "object_id": int(self.object_id), "kind": self.kind,
            "center": _round(self.center), "center_input": _round(center_input),
            "forward": _round(self.forward), "size": _round(self.size),
            "height": round(float(self.height), 5), "has_backrest": bool(self.has_backrest),
            "confidence": round(float(self.confidence), 4),
        }
        if self.tags:  # optional: absent (not empty) when there are none, so older documents stay byte-identical
            out["tags"] = list(self.tags)
        return out

    @classmethod
    def from_json(cls, d: dict) -> "Seat":
        """Parse one entry of a seats JSON ``seats`` list."""
        try:
            return cls(id=int(d["id"]), object_id=int(d["object_id"]), kind=d["kind"],
                       center=d["center"], forward=d["forward"], size=d["size"],
                       height=float(d["height"]), has_backrest=bool(d["has_backrest"]),
                       confidence=float(d.get("confidence", 1.0)),
                       center_input=d.get("center_input"), tags=tuple(d.get("tags", ())))
        except KeyError as exc:
            raise InputError(f"seat entry is missing the field {exc}") from exc


@dataclass
class SceneObject:
    """A piece of furniture (or other object) found in a room.

    Attributes:
        id: object index.
        kind: chair, stool, sofa, bench, table, shelf, other, ... (generated hard rooms add
            bed and counter: objects without seats; ``other`` is clutter there).
        bbox_min, bbox_max: (3,) float64, world frame, metres: axis-aligned bounds.
        points: number of scan points assigned to it.
    """

    id: int
    kind: str
    bbox_min: np.ndarray
    bbox_max: np.ndarray
    points: int = 0

    def __post_init__(self) -> None:
        self.bbox_min = _vec(self.bbox_min, 3, "bbox_min")
        self.bbox_max = _vec(self.bbox_max, 3, "bbox_max")

    def to_json(self) -> dict:
        """The object as a JSON-ready dict."""
        return {"id": int(self.id), "kind": self.kind, "bbox_min": _round(self.bbox_min),
                "bbox_max": _round(self.bbox_max), "points": int(self.points)}

    @classmethod
    def from_json(cls, d: dict) -> "SceneObject":
        """Parse one entry of a seats JSON ``objects`` list."""
        return cls(id=int(d["id"]), kind=str(d["kind"]), bbox_min=d["bbox_min"],
                   bbox_max=d["bbox_max"], points=int(d.get("points", 0)))


@dataclass
class SeatsDocument:
    """The seats JSON document: seats and objects of one room, plus the input's frame.

    Attributes:
        input: the input file name (as given).
        input_to_world: (4, 4) float64, affine map from the input's frame to the world frame.
        seats: detected (or true) seats.
        objects: the objects they belong to (and other furniture).
    """

    input: str
    input_to_world: np.ndarray = field(default_factory=lambda: np.eye(4))
    seats: list[Seat] = field(default_factory=list)
    objects: list[SceneObject] = field(default_factory=list)

    def to_json(self) -> dict:
        """The document as a JSON-ready dict."""
        return {"input": self.input,
                "input_to_world": [_round(row, 8) for row in np.asarray(self.input_to_world)],
                "seats": [s.to_json() for s in self.seats],
                "objects": [o.to_json() for o in self.objects]}

    def dumps(self) -> str:
        """The document as JSON text, one line per vector (readable, still plain JSON)."""
        text = json.dumps(self.to_json(), indent=1)
        text = _NUMBER_LIST.sub(lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
        return _TAG_LIST.sub(lambda m: '"tags": [' + " ".join(m.group(1).split()) + "]", text)

    def save(self, path: str | os.PathLike) -> None:
        """Write the document to ``path`` atomically."""
        write_text(path, self.dumps() + "\n")

    @classmethod
    def load(cls, path: str | os.PathLike) -> "SeatsDocument":
        """Read a seats JSON file.

        Raises:
            InputError: the file is missing, not JSON, or not a seats document.
        """
        try:
            d = json.loads(Path(path).read_text())
            return cls(input=str(d.get("input", "")),
                       input_to_world=np.asarray(d.get("input_to_world", np.eye(4)), dtype=np.float64),
                       seats=[Seat.from_json(s) for s in d.get("seats", [])],
                       objects=[SceneObject.from_json(o) for o in d.get("objects", [])])
        except FileNotFoundError as exc:
            raise InputError(f"seats file not found: {path}") from exc
        except (json.JSONDecodeError, TypeError, AttributeError) as exc:
            raise InputError(f"{path} is not a seats JSON document: {exc}") from exc


@dataclass
class Trajectory:
    """A simulated or kinematic motion of a whole MuJoCo model (``RUN/trajectory.npz``).

    Attributes:
        qpos: (T, nq) float64, MuJoCo generalized positions per frame.
        time: (T,) float64, seconds, increasing.
        fps: frames per second of ``qpos``.
    """

    qpos: np.ndarray
    time: np.ndarray
    fps: float

    def __post_init__(self) -> None:
        self.qpos = np.ascontiguousarray(self.qpos, dtype=np.float64)
        self.time = np.ascontiguousarray(self.time, dtype=np.float64).reshape(-1)
        if self.qpos.ndim != 2 or self.qpos.shape[0] != self.time.shape[0] or self.qpos.shape[0] == 0:
            raise InputError(f"trajectory `qpos` should be (T, nq) with T = len(time) > 0: "
                             f"got qpos {self.qpos.shape}, time {self.time.shape}")
        if not np.all(np.isfinite(self.qpos)):
            raise InputError("trajectory `qpos` holds NaN or infinite values")

    def check_model(self, nq: int) -> None:
        """Raise InputError unless this trajectory fits a model with ``nq`` positions."""
        if self.qpos.shape[1] != nq:
            raise InputError(f"trajectory has {self.qpos.shape[1]} positions per frame but the "
                             f"model has nq = {nq}: it was recorded in another scene")

    def save(self, path: str | os.PathLike) -> None:
        """Write ``qpos``, ``time``, ``fps`` to an npz file atomically."""
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, qpos=self.qpos, time=self.time, fps=np.float64(self.fps))

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Trajectory":
        """Read a trajectory npz file.

        Raises:
            InputError: missing file or fields.
        """
        try:
            with np.load(path) as z:
                return cls(qpos=z["qpos"], time=z["time"], fps=float(z["fps"]))
        except FileNotFoundError as exc:
            raise InputError(f"trajectory file not found: {path}") from exc
        except (KeyError, ValueError, OSError) as exc:
            raise InputError(f"{path} is not a trajectory npz (qpos, time, fps): {exc}") from exc


def _round(values, ndigits: int = 5) -> list[float]:
    return [round(float(v), ndigits) for v in np.asarray(values).reshape(-1)]
