"""Physics budget: raw ``mj_step`` throughput at 240 Hz of one humanoid, standing and seated.

Two scenes: the humanoid standing on the floor (``floor_spec``), and the humanoid seated on a
procedural chair (``scenesit.synth.make_chair``, convex-decomposed by
``scenesit.affordance.decompose``, its hulls added as static mesh geoms). In each, the PD targets
hold the pose; timing starts after 1 s of settling. Measured: a Python loop of ``mj_step`` on one
core, and ``mujoco.rollout`` (C loop) on 0 worker threads (the calling thread) and on 2 threads,
plus the contact count (``data.ncon``).

Run: ``python -m benchmarks.bench_physics`` (writes benchmarks/results/physics.md).
"""
from __future__ import annotations

import os
import platform
import time

import mujoco
import numpy as np
from mujoco import rollout

from scenesit import conventions
from scenesit.sim.humanoid import HumanoidIndex, add_humanoids, floor_spec, set_pose, sitting_qpos

_SETTLE_STEPS = conventions.PHYSICS_HZ  # 1 s
_LOOP_STEPS = 10 * conventions.PHYSICS_HZ  # 10 s of simulated time
_BATCH = 4  # rollouts per rollout() call
_COMMAND = "python -m benchmarks.bench_physics"


def _add_chair(spec: mujoco.MjSpec, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """Add a decomposed procedural chair (static) at the origin; return its seat centre and yaw."""
    from scenesit.affordance.decompose import decompose
    from scenesit.synth import make_chair

    chair = make_chair("plain", rng, seat_height=0.43)
    for i, hull in enumerate(decompose(chair.mesh)):
        spec.add_mesh(name=f"chair_hull_{i}", uservert=np.asarray(hull, dtype=np.float64).ravel().tolist())
        geom = spec.worldbody.add_geom(name=f"chair_hull_{i}", type=mujoco.mjtGeom.mjGEOM_MESH,
                                       meshname=f"chair_hull_{i}")
        geom.contype, geom.conaffinity = conventions.CONTACT_WORLD
    seat = chair.seats[0]
    return np.asarray(seat.center, dtype=np.float64), float(np.arctan2(seat.forward[1], seat.forward[0]))


def _scene(kind: str) -> tuple[mujoco.MjModel, mujoco.MjData, int]:
    """A settled scene ("stand" or "seated"), and its geom count."""
    spec = floor_spec()
    seat = _add_chair(spec, np.random.default_rng(0)) if kind == "seated" else None
    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    data = mujoco.MjData(model)
    idx = HumanoidIndex.from_model(model, prefix)
    set_pose(model, data, idx, (0.0, 0.0, 0.0) if seat is None else sitting_qpos(*seat))
    for _ in range(_SETTLE_STEPS):
        mujoco.mj_step(model, data)
    return model, data, model.ngeom


def _python_loop(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[float, float, float]:
    """Steps/s of a Python ``mj_step`` loop, mean and max ncon, from the settled state."""
    ncon = np.empty(_LOOP_STEPS)
    start = time.perf_counter()
    for i in range(_LOOP_STEPS):
        mujoco.mj_step(model, data)
        ncon[i] = data.ncon
    return _LOOP_STEPS / (time.perf_counter() - start), float(ncon.mean()), float(ncon.max())


def _rollout(model: mujoco.MjModel, data: mujoco.MjData, nthread: int) -> tuple[float, float]:
    """Total steps/s of ``_BATCH`` open-loop rollouts (constant PD targets); final pelvis height."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    control = np.tile(data.ctrl, (_BATCH, 1, 1))  # (nbatch, 1, nu): held for every step
    datas = [mujoco.MjData(model) for _ in range(max(1, nthread))]
    with rollout.Rollout(nthread=nthread) as pool:
        pool.rollout(model, datas, state0[None], control, nstep=10)  # warm-up (thread start)
        start = time.perf_counter()
        states, _ = pool.rollout(model, datas, np.tile(state0, (_BATCH, 1)), control, nstep=_LOOP_STEPS)
        elapsed = time.perf_counter() - start
    pelvis_z = float(states[:, -1, 1 + 2].mean())  # FULLPHYSICS state: time, then qpos
    return _BATCH * _LOOP_STEPS / elapsed, pelvis_z


def main() -> str:
    """Measure both scenes; return the markdown section."""
    rows = []
    for kind in ("stand", "seated"):
        model, data, ngeom = _scene(kind)
        z0 = float(data.qpos[2])
        loop, ncon_mean, ncon_max = _python_loop(model, data)
        model, data, _ = _scene(kind)
        c_one, _ = _rollout(model, data, 0)
        c_two, z_end = _rollout(model, data, 2)
        rows.append(f"| {kind} | {ngeom} | {loop:,.0f} | {c_one:,.0f} | {c_two:,.0f} | {ncon_mean:.1f} / {ncon_max:.0f} "
                    f"| {z0:.3f} -> {z_end:.3f} |")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return "\n".join([
        "## physics",
        "",
        f"Command: `{_COMMAND}`. MuJoCo {mujoco.__version__}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores (1-min load {load:.1f} at the end), timestep {conventions.SIM_DT:.6f} s "
        f"(240 Hz), implicitfast + Newton. One humanoid (21 PD position actuators) holding its pose; "
        f"{_LOOP_STEPS} steps (10 s simulated) after 1 s settling; rollouts: {_BATCH} trajectories per call.",
        "",
        "| scene | geoms | mj_step loop, 1 core (steps/s) | rollout, calling thread (steps/s) "
        "| rollout, 2 threads (total steps/s) | contacts mean / max | pelvis z start -> end (m) |",
        "|---|---|---|---|---|---|---|",
        *rows,
        "",
        "Seated: procedural `plain` chair (seed 0, seat 0.43 m), CoACD hulls as static mesh geoms; the pelvis "
        "capsule rests on the seat.",
    ])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("physics", main())
