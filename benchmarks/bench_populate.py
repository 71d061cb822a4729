"""populate-room over generated rooms: seated people, one person a seat, nobody inside furniture or another.

For each seed, ``make_room`` writes a procedural room and its simulated scan; ``populate_room``
builds the scene from the scan (detected seats, not the truth), spawns one person per seat and
simulates them for 20 s with the chosen controller. Per room: seats found, people, seated (the
DESIGN.md success rule), whether any seat got two people, the deepest person-person and
person-furniture contact at the end (over 2 cm counts as "inside"), falls, and the wall time.

    .venv/bin/python -m benchmarks.bench_populate [--rooms 20] [--realism easy|hard] [--controller NAME] \
        [--seats 3-6|any] [--policy SUBTASK=FILE ...] [--print]

``--seats LO-HI`` (default ``3-6``, the population issue 9's figure is defined on) keeps only rooms whose
generated truth has that many seats: seeds are taken in order from ``--first-seed`` and a room outside the
range is skipped before it is scanned, until ``--rooms`` rooms are measured; ``any`` takes every seed
(up to 12 seats a room, as the sections measured before this option).

The default controller is ``scripted`` (the rule-timed hierarchy over the shipped subtask policies);
the name of a shipped meta policy is the learned hierarchy with it (``meta-planned`` is ``populate-room``'s
default, ``meta`` the full model of ``evaluate``); with ``hold-pose`` nobody sits,
and the rest of the figures (planning succeeds, nobody inside anything) still hold. Each realism and
controller is its own RESULTS.md section. ``--policy SUBTASK=FILE`` runs a candidate (a training run's
``best.pt``) in place of a shipped subtask policy; use it with ``--print``, since RESULTS.md is for what ships.
"""
from __future__ import annotations

import argparse
from collections import Counter
import tempfile
import time
from pathlib import Path

from scenesit.errors import ScenesitError
from scenesit.pipeline import populate_room
from scenesit.synth import make_room

_INSIDE = 0.02
"""Metres of penetration at the end that count as ending inside furniture or another person."""


def _one(seed: int, realism: str, controller: str, tmp: Path, policies: dict[str, str] | None = None) -> dict:
    start = time.perf_counter()
    make_room(seed, tmp / f"room{seed}", n_points=200_000, realism=realism)
    try:
        r = populate_room(tmp / f"room{seed}" / "scan.ply", tmp / f"run{seed}", video=False, controller=controller,
                          seed=seed, policies=policies)
    except ScenesitError as exc:
        return {"seed": seed, "error": str(exc), "wall_s": time.perf_counter() - start}
    seats = [p.seat for p in r.people]
    return {"seed": seed, "seats": r.seats_found, "people": len(r.people), "seated": r.seated,
            "shared_seat": len(seats) != len(set(seats)), "pp": r.sim.get("final_penetration_people_m", 0.0),
            "pf": r.sim.get("final_penetration_furniture_m", 0.0),
            "fell": sum(p.fell_at is not None for p in r.people), "wall_s": time.perf_counter() - start,
            "failures": [_failure(p) for p in r.people if not p.success],
            "paths": [(p.path_m, p.success) for p in r.people]}


def _failure(person) -> str:
    """How a person who did not sit failed: "fell in SUBTASK" (the subtask running when the pelvis fell;
    "fell before setting off" while standing for their turn) or "ended in SUBTASK" (still standing when
    time ran out)."""
    if person.fell_at is not None and person.fell_at < person.departed_at:
        return "fell before setting off"
    if person.fell_at is None:
        return f"ended in {person.subtasks[-1] if person.subtasks else 'nothing'}"
    running = [name for name, t in zip(person.subtasks, person.subtask_starts) if t <= person.fell_at]
    return f"fell in {running[-1] if running else person.subtasks[0]}"


def _by_path(paths: list[tuple[float, bool]]) -> str:
    """Seated / people by planned path length."""
    bins = ((0.0, 2.5), (2.5, 4.0), (4.0, float("inf")))
    parts = []
    for lo, hi in bins:
        inside = [ok for length, ok in paths if lo <= length < hi]
        label = f"{lo:g}-{hi:g} m" if hi < float("inf") else f"over {lo:g} m"
        parts.append(f"{label} {sum(inside)} of {len(inside)}")
    return ", ".join(parts)


def _seed_range(first_seed: int, rooms: int, realism: str, seats: tuple[int, int] | None) -> list[int]:
    """The first ``rooms`` seeds from ``first_seed`` whose generated room has ``seats`` (lo, hi) true seats
    (None: any)."""
    if seats is None:
        return list(range(first_seed, first_seed + rooms))
    from scenesit.synth import generate_room
    out, seed = [], first_seed
    while len(out) < rooms:
        if seats[0] <= len(generate_room(seed, realism).seats) <= seats[1]:
            out.append(seed)
        seed += 1
    return out


def main(rooms: int = 20, realism: str = "easy", controller: str = "scripted", first_seed: int = 3000,
         policies: dict[str, str] | None = None, seats: tuple[int, int] | None = (3, 6)) -> str:
    """Measure and return the markdown section (``seats``: the rooms' true seat count range, None: any)."""
    rows = ["| seed | seats | people | seated | a seat shared | deepest contact person-person / -furniture (cm) "
            "| fell | wall (s) |", "|---|---|---|---|---|---|---|---|"]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        seeds = _seed_range(first_seed, rooms, realism, seats)
        for seed in seeds:
            res = _one(seed, realism, controller, Path(tmp), policies)
            results.append(res)
            if "error" in res:
                rows.append(f"| {seed} | - | - | - | - | {res['error']} | - | {res['wall_s']:.0f} |")
                continue
            rows.append(f"| {seed} | {res['seats']} | {res['people']} | {res['seated']} | "
                        f"{'yes' if res['shared_seat'] else 'no'} | {100 * res['pp']:.1f} / {100 * res['pf']:.1f} | "
                        f"{res['fell']} | {res['wall_s']:.0f} |")
    ok = [r for r in results if "error" not in r]
    people = sum(r["people"] for r in ok)
    seated = sum(r["seated"] for r in ok)
    inside = sum(r["pp"] > _INSIDE or r["pf"] > _INSIDE for r in ok)
    failures = Counter(f for r in ok for f in r["failures"])
    why = ", ".join(f"{what} {count}" for what, count in failures.most_common()) or "none"
    span = "any" if seats is None else f"{seats[0]}-{seats[1]}"
    which = (f"Seeds {seeds[0]}-{seeds[-1]}" if seats is None else
             f"The first {rooms} seeds from {first_seed} whose room has {span} true seats ({', '.join(map(str, seeds))})")
    return "\n".join([
        f"## populate-room over {rooms} generated rooms ({realism}, {span} seats, controller {controller})", "",
        f"Command: `.venv/bin/python -m benchmarks.bench_populate --rooms {rooms} --realism {realism} "
        f"--controller {controller} --seats {span}"
        f"{''.join(f' --policy {k}={v}' for k, v in (policies or {}).items())}`. "
        f"{which}, 200k-point scans, one person "
        "per detected seat, 20 s each from setting off (people bound for neighbouring seats take turns).", "",
        *rows, "",
        f"{len(ok)} of {rooms} rooms planned and simulated; {seated} of {people} people seated "
        f"({100 * seated / max(people, 1):.1f} %); rooms with a shared seat: "
        f"{sum(r['shared_seat'] for r in ok)}; rooms where someone ends inside furniture or another person "
        f"(over {100 * _INSIDE:.0f} cm): {inside}.", "",
        f"People not seated: {why}. Seated by planned path length: "
        f"{_by_path([x for r in ok for x in r['paths']])}.", ""])


if __name__ == "__main__":
    from benchmarks.run import write_section

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rooms", type=int, default=20)
    parser.add_argument("--realism", choices=("easy", "hard"), default="easy")
    parser.add_argument("--controller", default="scripted")
    parser.add_argument("--first-seed", type=int, default=3000)
    parser.add_argument("--seats", default="3-6", help="LO-HI true seats a room (rooms outside are skipped), or any")
    parser.add_argument("--policy", action="append", default=[], metavar="SUBTASK=FILE",
                        help="a candidate weights file in place of a shipped subtask policy (repeatable)")
    parser.add_argument("--print", action="store_true", help="print the section instead of storing it")
    a = parser.parse_args()
    seats = None if a.seats == "any" else tuple(int(x) for x in a.seats.split("-", 1))
    text = main(a.rooms, a.realism, a.controller, a.first_seed, dict(x.split("=", 1) for x in a.policy), seats)
    name = (f"populate-{a.realism}" + ("" if a.controller == "scripted" else f"-{a.controller}")
            + ("" if seats is None else f"-seats{a.seats}"))
    print(text) if a.print else write_section(name, text)
