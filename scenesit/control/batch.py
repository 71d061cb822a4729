"""Many humanoid worlds stepped together: the environment loop every subtask shares.

``BatchEnv`` owns ``n`` MuJoCo worlds (each an ``MjData`` of one of a few scene variants, e.g. one
per chair), steps them on a thread pool (``mj_step`` releases the GIL, so two threads use two
cores), and after every control step gathers what the tasks read into one ``SimBatch`` of arrays.
The task (``scenesit.control.tasks``) decides what is observed, rewarded and terminated, on those
arrays; this module knows nothing of rewards.

One control step (60 Hz) is ``PHYSICS_HZ // CONTROL_HZ`` = 4 physics steps (240 Hz) with the PD
targets held.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np

from scenesit.conventions import CONTROL_HZ, PHYSICS_HZ, SEAT_TOUCH
from scenesit.sim.humanoid import QPOS_SIZE, HumanoidIndex

SUBSTEPS = PHYSICS_HZ // CONTROL_HZ
"""Physics steps per control step (4)."""
NV = QPOS_SIZE - 1
"""qvel entries of one humanoid (27)."""


@dataclass
class World:
    """One scene variant: a compiled model with one humanoid, and where its seat is (if any).

    Attributes:
        model: compiled model; the humanoid is its only free body (static furniture), so
            ``qpos[:28]`` and ``qvel[:27]`` are the humanoid's.
        idx: the humanoid's addresses.
        floor_geom: geom id of the floor plane.
        seat_geoms: (k,) geom ids of the seating object (empty: no seat).
        seat_center: (3,) world frame, metres (``Seat.center``); zeros when no seat.
        seat_forward: (2,) unit horizontal facing direction of the seat.
        seat_size: (2,) width, depth of the place, metres.
        name: what this variant is (e.g. the chair style), for logs.
    """

    model: mujoco.MjModel
    idx: HumanoidIndex
    floor_geom: int
    seat_geoms: np.ndarray
    seat_center: np.ndarray
    seat_forward: np.ndarray
    seat_size: np.ndarray
    name: str = ""


@dataclass
class SimBatch:
    """What every task reads after a control step, one row per world.

    Attributes:
        qpos: (n, 28) humanoid qpos (root xyz world m, quaternion wxyz, 21 joint angles rad).
        qvel: (n, 27) humanoid qvel (root linear world m/s, angular body rad/s, joints rad/s).
        head_z: (n,) head centre height, metres.
        up_z: (n,) z component of the torso's up axis (1 upright, 0 horizontal).
        feet: (n, 2) foot contact flags {0, 1}, left then right.
        body_on_floor: (n,) whether a humanoid geom other than the feet touches the floor.
        on_seat: (n,) whether the pelvis touches the seat inside its footprint grown by 5 cm and
            within 10 cm of its height (the DESIGN.md success contact).
        on_furniture: (n,) whether any humanoid geom (the feet too) touches the seating object.
    """

    qpos: np.ndarray
    qvel: np.ndarray
    head_z: np.ndarray
    up_z: np.ndarray
    feet: np.ndarray
    body_on_floor: np.ndarray
    on_seat: np.ndarray
    on_furniture: np.ndarray

    @classmethod
    def empty(cls, n: int) -> SimBatch:
        """Zeroed arrays for ``n`` worlds."""
        return cls(np.zeros((n, QPOS_SIZE)), np.zeros((n, NV)), np.zeros(n), np.zeros(n), np.zeros((n, 2)),
                   np.zeros(n, bool), np.zeros(n, bool), np.zeros(n, bool))


SEAT_MARGIN = 0.05
"""Seat footprint growth for the success contact, metres (DESIGN.md)."""
SEAT_HEIGHT_TOL = 0.10
"""Contact point within this of the seat height, metres (DESIGN.md)."""


_LEFT, _RIGHT, _BODY, _FLOOR, _PELVIS, _SEAT = 1, 2, 4, 8, 16, 32
"""Contact codes of a humanoid's left foot, right foot, other geoms, the floor, and (as extra bits) the
pelvis geoms and the seat's (bits: a contact's two codes OR-ed; the feet are not ``_BODY``, so a foot on
the floor is not a fall; no geom is both pelvis and seat, so both bits mean a pelvis-seat contact)."""
_FELL = _BODY | _FLOOR
_SAT = _PELVIS | _SEAT


def geom_mask(model: mujoco.MjModel, geoms: np.ndarray) -> np.ndarray:
    """(ngeom,) bool: True at ``geoms`` (looked up by index in the hot path instead of ``np.isin``)."""
    mask = np.zeros(model.ngeom, dtype=bool)
    mask[np.asarray(geoms, dtype=np.int64)] = True
    return mask


def pelvis_seat_points(model: mujoco.MjModel, data: mujoco.MjData, pelvis_mask: np.ndarray,
                       seat_mask: np.ndarray) -> np.ndarray:
    """(k, 3) world points where the pelvis touches the seating object, metres.

    The listed pelvis-seat contacts; when there are none, the nearest points of the seat's geoms to a
    pelvis geom within ``SEAT_TOUCH`` (``mj_geomDistance``), so a resting pelvis that drops out of the
    contact list for a solver step still touches. Empty when neither.
    """
    n = data.ncon
    if n:
        pairs = data.contact.geom[:n]
        a, b = pairs[:, 0], pairs[:, 1]
        hit = (pelvis_mask[a] & seat_mask[b]) | (pelvis_mask[b] & seat_mask[a])
        if hit.any():
            return data.contact.pos[:n][hit]
    return _touch_points(model, data, np.flatnonzero(pelvis_mask).tolist(),
                         geom_boxes(model, data, np.flatnonzero(seat_mask).tolist()))


def geom_boxes(model: mujoco.MjModel, data: mujoco.MjData, geoms: list[int]) -> list[tuple[int, tuple, tuple]]:
    """``(geom, (3,) low, (3,) high)`` world-axis bounding box of each of ``geoms``, metres, where they are in
    ``data`` (after ``mj_forward``); for static furniture, computed once."""
    boxes = []
    for g in geoms:
        center, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = data.geom_xmat[g].reshape(3, 3)
        mid, ext = data.geom_xpos[g] + rot @ center, np.abs(rot) @ half
        boxes.append((int(g), tuple((mid - ext).tolist()), tuple((mid + ext).tolist())))
    return boxes


def _touch_points(model: mujoco.MjModel, data: mujoco.MjData, pelvis: list[int],
                  seat: list[tuple[int, tuple, tuple]]) -> np.ndarray:
    """(k, 3) nearest points of the seat geoms (``seat``: ``geom_boxes``) to a ``pelvis`` geom within
    ``SEAT_TOUCH``, metres; a seat geom whose box lies further than that from the pelvis geom's bounding
    sphere is not measured (in Python: a handful of geoms; ``mj_geomDistance`` is the cost)."""
    points = []
    fromto = np.zeros(6)
    for p in pelvis:
        (px, py, pz), reach = data.geom_xpos[p].tolist(), float(model.geom_rbound[p]) + SEAT_TOUCH
        for g, (lx, ly, lz), (hx, hy, hz) in seat:
            dx, dy, dz = max(lx - px, 0.0, px - hx), max(ly - py, 0.0, py - hy), max(lz - pz, 0.0, pz - hz)
            if (dx * dx + dy * dy + dz * dz < reach * reach
                    and mujoco.mj_geomDistance(model, data, p, g, SEAT_TOUCH, fromto) < SEAT_TOUCH):
                points.append(fromto[3:].copy())
    return np.array(points).reshape(-1, 3)


def pelvis_on_seat(model: mujoco.MjModel, data: mujoco.MjData, pelvis_mask: np.ndarray, seat_mask: np.ndarray,
                   seat_center: np.ndarray, seat_forward: np.ndarray, seat_size: np.ndarray) -> bool:
    """Whether the pelvis touches the seat object inside the seat's footprint (DESIGN.md success contact).

    Args:
        model, data: after ``mj_step`` / ``mj_forward`` (its contacts).
        pelvis_mask: (ngeom,) bool, the pelvis geoms (``geom_mask``).
        seat_mask: (ngeom,) bool, the seating object's geoms.
        seat_center: (3,) world frame, metres.
        seat_forward: (2,) or (3,) unit facing direction (horizontal).
        seat_size: (2,) width, depth, metres.

    Returns:
        True when some touch point (``pelvis_seat_points``) lies within the (width, depth) rectangle
        grown by ``SEAT_MARGIN`` and within ``SEAT_HEIGHT_TOL`` of the seat height.
    """
    return _in_seat(pelvis_seat_points(model, data, pelvis_mask, seat_mask),
                    _footprint(seat_center, seat_forward, seat_size))


def _footprint(seat_center: np.ndarray, seat_forward: np.ndarray, seat_size: np.ndarray) -> tuple[float, ...]:
    """The seat's success footprint as plain floats: centre x, y, z, forward x, y, half width, half depth."""
    return (*(float(v) for v in seat_center[:3]), float(seat_forward[0]), float(seat_forward[1]),
            float(seat_size[0]) / 2 + SEAT_MARGIN, float(seat_size[1]) / 2 + SEAT_MARGIN)


def _in_seat(pos: np.ndarray, footprint: tuple[float, ...]) -> bool:
    """Whether some of the (k, 3) world points ``pos`` lies in the seat's success footprint (``pelvis_on_seat``,
    ``_footprint``); point by point in Python, as k is a handful."""
    cx, cy, cz, fx, fy, half_width, half_depth = footprint
    for x, y, z in pos.tolist():
        dx, dy = x - cx, y - cy
        if (abs(dx * fx + dy * fy) <= half_depth and abs(-dx * fy + dy * fx) <= half_width   # depth, width axes
                and abs(z - cz) <= SEAT_HEIGHT_TOL):
            return True
    return False


def _pelvis_reach(model: mujoco.MjModel, pelvis_geoms: np.ndarray) -> float:
    """Metres the pelvis geoms reach from the root in any pose (offset plus bounding radius); infinite when one
    hangs on a body other than the free root (its offset would not be the root's)."""
    if any(model.body_parentid[model.geom_bodyid[g]] != 0 for g in pelvis_geoms):
        return float("inf")
    return max(float(np.linalg.norm(model.geom_pos[g]) + model.geom_rbound[g]) for g in pelvis_geoms)


class BatchEnv:
    """``n`` worlds stepped together; state in and ``SimBatch`` out.

    Args:
        worlds: the scene variants; world ``i`` of the batch uses ``worlds[i % len(worlds)]``.
        n: number of worlds in the batch.
        threads: stepping threads (1: the calling thread only).
    """

    def __init__(self, worlds: list[World], n: int, *, threads: int = 1) -> None:
        if not worlds:
            raise ValueError("`worlds` should hold at least one scene variant: got none")
        for w in worlds:
            if w.model.nq != QPOS_SIZE or w.model.nv != NV:
                raise ValueError(f"world {w.name!r} should hold one humanoid and static furniture "
                                 f"(nq {QPOS_SIZE}, nv {NV}): got nq {w.model.nq}, nv {w.model.nv}")
        self.worlds = worlds
        self.n = n
        self.world_of = np.arange(n) % len(worlds)
        self.datas = [mujoco.MjData(worlds[k].model) for k in self.world_of]
        self._world_list = [worlds[k] for k in self.world_of]   # world i's variant, without numpy indexing
        self.ctrl = np.zeros((n, len(worlds[0].idx.actuators)))
        self.sim = SimBatch.empty(n)
        self._lo, self._hi = worlds[0].model.actuator_ctrlrange[worlds[0].idx.actuators].T.copy()
        self.threads = max(1, int(threads))
        self._pool = ThreadPoolExecutor(self.threads) if self.threads > 1 else None
        bounds = np.linspace(0, n, self.threads + 1).astype(int)
        self._chunks = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
        # Per world: a contact code per geom (``_LEFT`` ... ``_SEAT`` bits; OR-ed over a contact's two geoms,
        # one lookup tells every fact ``_gather`` needs; a Python list, as a dozen contacts are read faster
        # one by one than through numpy), the pelvis geoms and the seat geoms' boxes, and how far above the
        # seat the root may be while the pelvis could still touch it (its geoms' reach below the root, plus the
        # touch and height tolerances; higher, the seat contact check is skipped), the head's body id, and the
        # seat's footprint.
        self._contact_keys = []
        for w in worlds:
            code = np.zeros(w.model.ngeom, dtype=np.int64)
            code[np.asarray(w.idx.geoms, dtype=np.int64)] = _BODY
            code[int(w.idx.foot_geoms[0])], code[int(w.idx.foot_geoms[1])] = _LEFT, _RIGHT
            code[np.asarray(w.idx.pelvis_geoms, dtype=np.int64)] |= _PELVIS
            code[np.asarray(w.seat_geoms, dtype=np.int64)] |= _SEAT
            code[w.floor_geom] = _FLOOR
            reach = _pelvis_reach(w.model, w.idx.pelvis_geoms) + SEAT_TOUCH + SEAT_HEIGHT_TOL + 0.01
            head = mujoco.mj_name2id(w.model, mujoco.mjtObj.mjOBJ_BODY, w.idx.prefix + "head")
            posed = mujoco.MjData(w.model)
            mujoco.mj_forward(w.model, posed)   # where the static seat geoms stand, for good
            self._contact_keys.append((code.tolist(), [int(g) for g in w.idx.pelvis_geoms],
                                       geom_boxes(w.model, posed, [int(g) for g in w.seat_geoms]), reach, head,
                                       _footprint(w.seat_center, w.seat_forward, w.seat_size)))
        # Each world's state arrays, fetched once: the views stay valid as long as the MjData lives, and a
        # property read per step costs more than the copy it feeds.
        self._views = [(d.qpos, d.qvel, d.xpos, d.xmat) for d in self.datas]

    def close(self) -> None:
        """Stop the thread pool."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None

    def world(self, i: int) -> World:
        """The scene variant of batch world ``i``."""
        return self._world_list[i]

    def set_state(self, i: int, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Put world ``i`` in a state, aim the PD targets at its joint angles, refresh its row of ``sim``."""
        w, d = self.world(i), self.datas[i]
        mujoco.mj_resetData(w.model, d)
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        d.ctrl[w.idx.actuators] = qpos[7:]
        self.ctrl[i] = qpos[7:]
        mujoco.mj_forward(w.model, d)
        self._gather(i)

    def step(self, ctrl: np.ndarray) -> SimBatch:
        """One control step of every world with PD targets ``ctrl`` (n, 21) radians; returns ``sim``."""
        np.clip(ctrl, self._lo, self._hi, out=self.ctrl)
        if self._pool is None:
            self._step_chunk(0, self.n)
        else:
            list(self._pool.map(lambda c: self._step_chunk(*c), self._chunks))
        return self.sim

    def _step_chunk(self, lo: int, hi: int) -> None:
        for i in range(lo, hi):
            w, d = self.world(i), self.datas[i]
            d.ctrl[w.idx.actuators] = self.ctrl[i]
            mujoco.mj_step(w.model, d, nstep=SUBSTEPS)
            self._gather(i)

    def _gather(self, i: int) -> None:
        """Copy world ``i``'s state and contact facts into row ``i`` of ``sim``."""
        w, d, s = self.world(i), self.datas[i], self.sim
        code, pelvis, seat, reach, head, footprint = self._contact_keys[self.world_of[i]]
        qpos, qvel, xpos, xmat = self._views[i]
        s.qpos[i] = qpos
        s.qvel[i] = qvel
        s.head_z[i] = xpos[head, 2]
        s.up_z[i] = xmat[w.idx.torso_body, 8]
        seen, fell, sat = 0, False, []
        contact = d.contact if d.ncon else None
        if contact is not None:
            for j, (a, b) in enumerate(contact.geom.tolist()):
                c = code[a] | code[b]                     # which kinds of geom this contact joins
                seen |= c
                fell = fell or c & _FELL == _FELL
                if c & _SAT == _SAT:
                    sat.append(j)
        s.feet[i, 0] = float(bool(seen & _LEFT))
        s.feet[i, 1] = float(bool(seen & _RIGHT))
        s.body_on_floor[i] = fell
        s.on_furniture[i] = bool(seen & _SEAT)   # static geoms never touch each other: the other is the humanoid
        near = False
        if seat:
            (x, y, z), (cx, cy, cz) = qpos[:3].tolist(), footprint[:3]
            near = z - cz < reach and (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2 < 0.16   # root within 0.4 m
        if near:   # the listed pelvis-seat contacts, else the seat's points within touch (``pelvis_seat_points``)
            pos = contact.pos[sat] if sat else _touch_points(w.model, d, pelvis, seat)
            near = _in_seat(pos, footprint)
        s.on_seat[i] = near
