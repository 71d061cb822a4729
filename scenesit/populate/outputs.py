"""The run files of a populated room, written into its (temporary) output folder.

- ``scene.xml``: the model the run ran in (room + every humanoid); meshes in ``scene/meshes``.
- ``seats.json``: the room's seats (``scenesit render`` draws them).
- ``trajectory.npz``: whole-model ``qpos`` (T, nq), ``time`` (T,) seconds, ``fps`` (60).
- ``trajectories.npz``: per person, aligned with ``time``: ``qpos`` (T, n, 28) (root xyz, root
  quaternion wxyz, 21 joint angles), ``pelvis`` (T, n, 3) world metres, ``subtask`` (T, n) int16
  indices into ``subtask_names``; ``labels`` (n,), ``seat`` (n,) seat ids, ``start`` (n, 3)
  x, y, yaw; the planned paths as ``waypoints`` (K, 2) with ``waypoint_offsets`` (n + 1,): person
  k's path is ``waypoints[offsets[k]:offsets[k + 1]]``.
- ``result.json``: DESIGN.md's run result (``people``: seat, success, min_dist, time_to_sit, subtasks).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np

from scenesit.errors import ScenesitError
from scenesit.populate.report import PersonReport
from scenesit.populate.room import RoomPlan
from scenesit.populate.simulate import Person, SimResult
from scenesit.schema import SeatsDocument, Trajectory

SCENE_DIR = "scene"
"""The room's scene folder inside the output (``build-scene``'s output, without people)."""


def person_reports(plan: RoomPlan, people: Sequence[Person], result: SimResult) -> list[PersonReport]:
    """One ``PersonReport`` per person from the plan and the simulation."""
    out = []
    for k, (p, o) in enumerate(zip(people, result.people)):
        out.append(PersonReport(
            id=k, label=p.label, seat=int(p.seat.id), seat_kind=p.seat.kind,
            start=tuple(float(v) for v in p.start), success=o.success, time_to_sit=o.time_to_sit,
            min_dist=o.min_dist, subtasks=list(o.subtasks), subtask_starts=list(o.subtask_starts),
            path_m=plan.routes[k].length, walked_m=o.walked_m, waited_s=o.waited_s, replans=o.replans,
            fell_at=o.fell_at, waypoints=np.asarray(o.waypoints).tolist(), departed_at=o.departed_at))
    return out


def write_run(folder: Path, spec: mujoco.MjSpec, seats: SeatsDocument, people: Sequence[Person],
              result: SimResult, reports: Sequence[PersonReport], controller: str) -> dict[str, str]:
    """Write the run files into ``folder`` (which already holds ``scene/``).

    Args:
        folder: the output folder being built (temporary).
        spec: the populated scene spec (its ``meshdir`` is pointed at ``folder/scene/meshes``).
        seats: the room's seats.
        people: the simulated people.
        result: the simulation.
        reports: the people's reports (``result.json``).
        controller: the controller's name.

    Returns:
        The files written: name -> path relative to ``folder``.

    Raises:
        ScenesitError: the written scene.xml does not load on its own.
    """
    # to_xml compiles, resolving meshdir from the working directory: write it absolute (the
    # temporary folder), then make it relative to the file so the folder can move.
    spec.meshdir = str((folder / SCENE_DIR / "meshes").resolve())
    xml = spec.to_xml().replace(f'meshdir="{spec.meshdir}"', f'meshdir="{SCENE_DIR}/meshes"', 1)
    (folder / "scene.xml").write_text(xml)
    try:
        model = mujoco.MjModel.from_xml_path(str(folder / "scene.xml"))
    except ValueError as exc:
        raise ScenesitError(f"the run's scene.xml does not load on its own: {exc}") from exc
    if model.nq != result.qpos.shape[1]:
        raise ScenesitError(f"the written scene.xml has nq = {model.nq}, the run {result.qpos.shape[1]}")
    seats.save(folder / "seats.json")
    Trajectory(qpos=result.qpos, time=result.time, fps=result.fps).save(folder / "trajectory.npz")
    _write_trajectories(folder / "trajectories.npz", people, result)
    run = {"controller": controller, "kinematic": False, "fps": result.fps, "frames": int(len(result.time)),
           "duration_s": round(float(result.time[-1]), 4),
           "people": [{k: r.to_json()[k] for k in ("label", "seat", "success", "min_dist", "time_to_sit",
                                                   "subtasks")} for r in reports]}
    (folder / "result.json").write_text(json.dumps(run, indent=1) + "\n")
    return {"scene": "scene.xml", "scene_folder": f"{SCENE_DIR}/", "seats": "seats.json",
            "trajectory": "trajectory.npz", "trajectories": "trajectories.npz", "result": "result.json"}


def _write_trajectories(path: Path, people: Sequence[Person], result: SimResult) -> None:
    cols = [np.r_[np.arange(p.idx.root_qpos, p.idx.root_qpos + 7), p.idx.qpos] for p in people]
    qpos = np.stack([result.qpos[:, c] for c in cols], axis=1)
    paths = [np.asarray(o.waypoints, dtype=np.float64).reshape(-1, 2) for o in result.people]
    offsets = np.cumsum([0] + [len(w) for w in paths])
    with open(path, "wb") as f:
        np.savez_compressed(
            f, time=result.time, fps=np.float64(result.fps), qpos=qpos, pelvis=result.pelvis,
            subtask=result.subtask, subtask_names=np.array(result.subtask_names or [""]),
            labels=np.array([p.label for p in people]), seat=np.array([p.seat.id for p in people]),
            start=np.array([p.start for p in people]).reshape(-1, 3),
            waypoints=np.vstack(paths) if paths else np.zeros((0, 2)), waypoint_offsets=offsets)
