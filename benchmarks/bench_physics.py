"""Physics budget: raw ``mj_step`` throughput at 240 Hz of one humanoid, standing and seated.

Scenes: the humanoid standing on the floor (``floor_spec``), and the humanoid seated on a
procedural chair (``scenesit.synth.make_chair``, convex-decomposed by
``scenesit.affordance.decompose``, placed by ``scenesit.sim.scene.build_scene_spec``), static or
free. In each, the PD targets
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
from scenesit.sim.scene import SceneBody, build_scene_spec

_SETTLE_STEPS = conventions.PHYSICS_HZ  # 1 s
_LOOP_STEPS = 10 * conventions.PHYSICS_HZ  # 10 s of simulated time
_BATCH = 4  # rollouts per rollout() call
_REPEATS = 3  # timings per figure; the best is reported
_COMMAND = "python -m benchmarks.bench_physics"


def _chair_hulls() -> tuple[list[np.ndarray], np.ndarray, float]:
    """A decomposed procedural chair at the origin: its hulls, seat centre (3,) and seat yaw."""
    from scenesit.affordance.decompose import decompose
    from scenesit.synth import make_chair

    chair = make_chair("plain", np.random.default_rng(0), seat_height=0.43)
    seat = chair.seats[0]
    return decompose(chair.mesh), np.asarray(seat.center), float(np.arctan2(seat.forward[1], seat.forward[0]))


def _scene(kind: str) -> tuple[mujoco.MjModel, mujoco.MjData, int]:
    """A settled scene ("stand", "seated" on a static chair, "seated, free chair"), and the qpos
    address of the pelvis height."""
    if kind == "stand":
        spec, pose = floor_spec(), (0.0, 0.0, 0.0)
    else:
        hulls, center, yaw = _chair_hulls()
        spec = build_scene_spec([SceneBody("object_0", "chair", hulls, seating=True)], dynamic_furniture=kind != "seated")
        pose = sitting_qpos(center, yaw)
    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    free_joints = int(np.sum(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE))
    assert free_joints == (2 if kind == "seated, free chair" else 1), f"{kind}: {free_joints} free joints"
    data = mujoco.MjData(model)
    idx = HumanoidIndex.from_model(model, prefix)
    set_pose(model, data, idx, pose)
    for _ in range(_SETTLE_STEPS):
        mujoco.mj_step(model, data)
    return model, data, idx.root_qpos + 2


def _best_rates(run, steps: int) -> tuple[float, float]:
    """Best of ``_REPEATS`` calls of ``run()``: (steps per wall second, steps per CPU second of this process).

    The machine is shared, so the best wall time is the least disturbed; CPU time (all threads of the
    process) is insensitive to other processes but counts both threads of a 2-thread rollout.
    """
    wall, cpu = [], []
    for _ in range(_REPEATS):
        w0, c0 = time.perf_counter(), time.process_time()
        run()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return steps / min(wall), steps / min(cpu)


def _python_loop(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[tuple[float, float], float, float]:
    """Rates of a Python ``mj_step`` loop from the settled state; mean and max ncon."""
    ncon = []

    def run() -> None:
        for _ in range(_LOOP_STEPS):
            mujoco.mj_step(model, data)
            ncon.append(data.ncon)

    rates = _best_rates(run, _LOOP_STEPS)
    return rates, float(np.mean(ncon)), float(np.max(ncon))


def _rollout(model: mujoco.MjModel, data: mujoco.MjData, nthread: int, z_adr: int) -> tuple[tuple[float, float], float]:
    """Rates of ``_BATCH`` open-loop rollouts (constant PD targets) in one call; mean final pelvis height."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    initial = np.tile(state0, (_BATCH, 1))
    control = np.tile(data.ctrl, (_BATCH, 1, 1))  # (nbatch, 1, nu): held for every step
    datas = [mujoco.MjData(model) for _ in range(max(1, nthread))]
    out = {}
    with rollout.Rollout(nthread=nthread) as pool:
        pool.rollout(model, datas, state0[None], control[:1], nstep=10)  # warm-up (thread start)

        def run() -> None:
            out["states"], _ = pool.rollout(model, datas, initial, control, nstep=_LOOP_STEPS)

        rates = _best_rates(run, _BATCH * _LOOP_STEPS)
    pelvis_z = float(out["states"][:, -1, 1 + z_adr].mean())  # FULLPHYSICS state: time, then qpos
    return rates, pelvis_z


def _load() -> float:
    return os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")


def main() -> str:
    """Measure the three scenes; return the markdown section."""
    rows, load_start = [], _load()
    for kind in ("stand", "seated", "seated, free chair"):
        model, data, z_adr = _scene(kind)
        z0 = float(data.qpos[z_adr])
        (loop_wall, loop_cpu), ncon_mean, ncon_max = _python_loop(model, data)
        model, data, _ = _scene(kind)
        (one_wall, one_cpu), _ = _rollout(model, data, 0, z_adr)
        (two_wall, _), z_end = _rollout(model, data, 2, z_adr)
        rows.append(f"| {kind} | {model.ngeom} | {loop_wall:,.0f} ({loop_cpu:,.0f}) | {one_wall:,.0f} ({one_cpu:,.0f}) "
                    f"| {two_wall:,.0f} | {ncon_mean:.1f} / {ncon_max:.0f} | {z0:.3f} -> {z_end:.3f} |")
    return "\n".join([
        "## physics",
        "",
        f"Command: `{_COMMAND}`. MuJoCo {mujoco.__version__}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores, shared (1-min load average {load_start:.1f} at the start, {_load():.1f} at the "
        f"end); timestep {conventions.SIM_DT:.6f} s (240 Hz), implicitfast + Newton. One humanoid "
        f"(21 PD position actuators) holding its pose; {_LOOP_STEPS} steps (10 s simulated) after 1 s of "
        f"settling, best of {_REPEATS}; rollouts: {_BATCH} trajectories per call. Rates are steps per wall "
        "second, in brackets per CPU second of the process (what an idle core would give).",
        "",
        "| scene | geoms | mj_step loop, 1 thread (steps/s) | rollout, calling thread (steps/s) "
        "| rollout, 2 threads (total steps/s) | contacts mean / max | pelvis z start -> end (m) |",
        "|---|---|---|---|---|---|---|",
        *rows,
        "",
        "Seated: procedural `plain` chair (`make_chair`, seed 0, seat 0.43 m), CoACD hulls "
        "(`affordance.decompose`) in a `sim.scene.build_scene_spec` scene, static or (free chair) a free body; "
        "the humanoid in `sitting_qpos`, its pelvis capsule on the seat.",
    ])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("physics", main())
