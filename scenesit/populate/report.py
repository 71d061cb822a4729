"""``populate-room``'s typed report (``PopulateReport``) and its JSON form (``DIR/report.json``)."""
from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenesit.atomic import write_text

STATUS_OK = "ok"
STATUS_NO_SEATS = "no seats"
"""``PopulateReport.status`` values: people were simulated / the room has no seat (nobody simulated)."""
_NUMBER_LIST = re.compile(r"\[\s+([-+0-9.eE,\s]+?)\s+\]")
"""A JSON list of numbers spread over lines by ``indent`` (put back on one line)."""


@dataclass(frozen=True)
class PersonReport:
    """One person's run (world frame, metres, seconds).

    Attributes:
        id: person index (lower ids have right of way).
        label: humanoid prefix without ``_`` (``h0``): names its BVH and its bodies in ``scene.xml``.
        seat: the seat id (``seats.json``).
        seat_kind: chair, stool, sofa, bench or other.
        start: (x, y, yaw) where the person started, metres and radians.
        success: seated by the success rule (DESIGN.md): pelvis on the seat for 3.0 s unbroken.
        time_to_sit: seconds to the start of that contact, None when not seated.
        min_dist: smallest pelvis-to-seat-centre distance, metres.
        subtasks: the controller's subtasks in order; ``subtask_starts`` their start times.
        path_m: length of the planned path, metres.
        walked_m: how far the pelvis moved over the floor, metres.
        waited_s: seconds spent yielding to others; ``replans``: detours planned around them.
        fell_at: seconds at which the person fell (pelvis below 0.4 m off the seat), or None.
        waypoints: the last planned path, [[x, y], ...], the seat's front point last.
        departed_at: seconds at which the person set off (later than 0: they waited for their turn,
            people bound for neighbouring seats go one after another).
    """

    id: int
    label: str
    seat: int
    seat_kind: str
    start: tuple[float, float, float]
    success: bool
    time_to_sit: float | None
    min_dist: float
    subtasks: list[str]
    subtask_starts: list[float]
    path_m: float
    walked_m: float
    waited_s: float
    replans: int
    fell_at: float | None
    waypoints: list[list[float]]
    departed_at: float = 0.0

    def summary(self) -> str:
        """One line for a person reading the outcome."""
        outcome = "seated" if self.success else (f"fell at {self.fell_at:.1f} s" if self.fell_at is not None
                                                 else "not seated")
        return (f"{self.label}: {self.seat_kind} seat {self.seat} {outcome} (min dist {self.min_dist:.2f} m; "
                f"{' -> '.join(self.subtasks)})")

    def to_json(self) -> dict:
        """The person as a JSON-ready dict (the ``people`` entries of report.json and result.json)."""
        return {"id": self.id, "label": self.label, "seat": self.seat, "seat_kind": self.seat_kind,
                "start": [round(float(v), 4) for v in self.start], "success": bool(self.success),
                "time_to_sit": _r(self.time_to_sit), "min_dist": _r(self.min_dist),
                "subtasks": list(self.subtasks), "subtask_starts": [_r(t) for t in self.subtask_starts],
                "path_m": _r(self.path_m), "walked_m": _r(self.walked_m), "waited_s": _r(self.waited_s),
                "replans": int(self.replans), "fell_at": _r(self.fell_at), "departed_at": _r(self.departed_at),
                "waypoints": [[_r(x), _r(y)] for x, y in self.waypoints]}


@dataclass(frozen=True)
class PopulateReport:
    """What ``populate_room`` did and wrote.

    Attributes:
        out: the output folder.
        input: the room given (scan, mesh or scene folder).
        status: ``STATUS_OK`` or ``STATUS_NO_SEATS``.
        seed: the random seed (start points).
        controller: the controller's name (``hold-pose``: the scripted baseline, nobody sits).
        seats_found: seats in the room.
        people: one entry per person.
        duration_s: simulated seconds.
        timings_s: wall seconds per stage (``build-scene`` included).
        sim: physics figures: steps, steps per second, deepest contacts (metres).
        files: what was written, paths relative to ``out``.
        notes: remarks for the user (e.g. that seating waits on the learned controller).
    """

    out: Path
    input: str
    status: str
    seed: int
    controller: str
    seats_found: int
    people: list[PersonReport] = field(default_factory=list)
    duration_s: float = 0.0
    timings_s: dict[str, float] = field(default_factory=dict)
    sim: dict[str, float] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """People were simulated (the room had seats)."""
        return self.status == STATUS_OK

    @property
    def seated(self) -> int:
        """Number of people seated by the success rule."""
        return sum(p.success for p in self.people)

    @property
    def success_rate(self) -> float:
        """Seated people / people, 0-1 (0 with nobody)."""
        return self.seated / len(self.people) if self.people else 0.0

    def to_json(self) -> dict:
        """The report as a JSON-ready dict (``report.json``)."""
        return {"input": self.input, "status": self.status, "seed": self.seed, "controller": self.controller,
                "seats_found": self.seats_found, "humans": len(self.people), "seated": self.seated,
                "success_rate": round(self.success_rate, 4), "duration_s": _r(self.duration_s),
                "people": [p.to_json() for p in self.people],
                "timings_s": {k: _r(v) for k, v in self.timings_s.items()},
                "sim": {k: _r(v) if isinstance(v, float) else v for k, v in self.sim.items()},
                "files": dict(self.files), "notes": list(self.notes)}

    def save(self, path: str | os.PathLike) -> None:
        """Write the JSON to ``path`` atomically."""
        text = json.dumps(self.to_json(), indent=1)
        write_text(path, _NUMBER_LIST.sub(lambda m: "[" + " ".join(m.group(1).split()) + "]", text) + "\n")

    @classmethod
    def load(cls, path: str | os.PathLike) -> "PopulateReport":
        """Read a ``report.json`` back."""
        d = json.loads(Path(path).read_text())
        people = [PersonReport(id=p["id"], label=p["label"], seat=p["seat"], seat_kind=p["seat_kind"],
                               start=tuple(p["start"]), success=p["success"], time_to_sit=p["time_to_sit"],
                               min_dist=p["min_dist"], subtasks=p["subtasks"], subtask_starts=p["subtask_starts"],
                               path_m=p["path_m"], walked_m=p["walked_m"], waited_s=p["waited_s"],
                               replans=p["replans"], fell_at=p["fell_at"], waypoints=p["waypoints"],
                               departed_at=p.get("departed_at", 0.0))
                  for p in d["people"]]
        return cls(out=Path(path).parent, input=d["input"], status=d["status"], seed=d["seed"],
                   controller=d["controller"], seats_found=d["seats_found"], people=people,
                   duration_s=d["duration_s"], timings_s=d["timings_s"], sim=d["sim"], files=d["files"],
                   notes=d["notes"])


def _r(value: float | None, ndigits: int = 4) -> float | None:
    if value is None:
        return None
    value = float(value)
    return round(value, ndigits) if np.isfinite(value) else None
