"""Open-loop tracking of the reference clips: PD targets = the clip's joint angles, no policy.

For each clip the humanoid starts on the clip's first frame (pose and velocity); every 60 Hz
control step sets the PD targets to the reference joint angles at that time and runs 4
physics steps (240 Hz), the root free. Walk loops for 10 s; turns and sit hold their last
frame for 2 s after the clip. Sit starts standing in front of a procedural chair
(``scenesit.synth.make_chair`` "plain", seat 0.45 m, convex-decomposed by
``scenesit.affordance.decompose``), placed so the clip's pelvis ends on the seat centre.

Reported per clip: time until a fall (pelvis below 0.5 m or the torso tilted 60 deg more than
the reference's, which leans far forward in sit), the
tracking error over the first second (mean |joint angle error|, pelvis position error), the
*tracking horizon* (first time the mean joint error exceeds 0.15 rad or the pelvis drifts
0.25 m from the reference), the final heading change (turns) and, for sit, the final
pelvis-to-seat distance and whether the pelvis touches the seat.

A second table gives each clip's kinematic checks (``scenesit.motion.checks``).

Run: ``python -m benchmarks.bench_tracking`` (writes benchmarks/results/tracking.md).
"""
from __future__ import annotations

import time

import mujoco
import numpy as np

from scenesit import conventions
from scenesit.motion.checks import check_clip
from scenesit.motion.clip import ROOT_NQ, MotionClip
from scenesit.motion.kinematics import HumanoidKinematics
from scenesit.motion.library import CLIP_NAMES, load_clip
from scenesit.motion.playback import place_clip
from scenesit.motion.rotations import heading, tilt
from scenesit.sim.humanoid import HumanoidIndex, add_humanoids, floor_spec

_COMMAND = "python -m benchmarks.bench_tracking"
_SUBSTEPS = conventions.PHYSICS_HZ // conventions.CONTROL_HZ
_FALL_HEIGHT = 0.5      # m, pelvis
_FALL_TILT = np.radians(60.0)
_HORIZON_JOINT = 0.15   # rad, mean |joint error|
_HORIZON_ROOT = 0.25    # m, pelvis position error
_WALK_SECONDS = 10.0
_HOLD_SECONDS = 2.0


def _chair_scene() -> tuple[mujoco.MjSpec, np.ndarray, float]:
    """A floor with a decomposed procedural chair; (spec, seat centre (3,), seat yaw)."""
    from scenesit.affordance.decompose import decompose
    from scenesit.sim.scene import SceneBody, build_scene_spec
    from scenesit.synth import make_chair
    chair = make_chair("plain", np.random.default_rng(0), seat_height=0.45)
    seat = chair.seats[0]
    spec = build_scene_spec([SceneBody("object_0", "chair", decompose(chair.mesh))])
    return spec, np.asarray(seat.center, float), float(np.arctan2(seat.forward[1], seat.forward[0]))


def track(clip: MotionClip, spec: mujoco.MjSpec, seconds: float, seat_center: np.ndarray | None = None) -> dict:
    """Run open-loop tracking of ``clip`` in ``spec`` (a humanoid is added); returns the figures."""
    (prefix,) = add_humanoids(spec, 1)
    model = spec.compile()
    data = mujoco.MjData(model)
    idx = HumanoidIndex.from_model(model, prefix)
    data.qpos[idx.root_qpos:idx.root_qpos + ROOT_NQ] = clip.qpos[0, :ROOT_NQ]
    data.qpos[idx.qpos] = clip.qpos[0, ROOT_NQ:]
    data.qvel[idx.root_dof:idx.root_dof + 6] = clip.qvel[0, :6]
    data.qvel[idx.dof] = clip.qvel[0, 6:]
    mujoco.mj_forward(model, data)
    steps = int(round(seconds * conventions.CONTROL_HZ))
    fall_t, horizon_t = None, None
    joint_err, root_err = [], []
    chair_geoms = {g for g in range(model.ngeom) if model.geom(g).name.startswith("object_0")}
    kin = HumanoidKinematics()  # the reference's own torso tilt (sit leans far forward on purpose)
    for k in range(steps):
        t = k / conventions.CONTROL_HZ
        ref = clip.sample(t)
        data.ctrl[idx.actuators] = ref[ROOT_NQ:]
        for _ in range(_SUBSTEPS):
            mujoco.mj_step(model, data)
        ref_next = clip.sample(t + 1 / conventions.CONTROL_HZ)
        q = data.qpos[idx.qpos]
        root = data.qpos[idx.root_qpos:idx.root_qpos + ROOT_NQ]
        je = float(np.mean(np.abs(q - ref_next[ROOT_NQ:])))
        re = float(np.linalg.norm(root[:3] - ref_next[:3]))
        joint_err.append(je)
        root_err.append(re)
        if horizon_t is None and (je > _HORIZON_JOINT or re > _HORIZON_ROOT):
            horizon_t = t
        kin.forward(ref_next)
        extra_tilt = tilt(data.xquat[idx.torso_body]) - tilt(kin.data.xquat[kin.index.torso_body])
        if root[2] < _FALL_HEIGHT or extra_tilt > _FALL_TILT:
            fall_t = t
            horizon_t = t if horizon_t is None else horizon_t
            break
    first = slice(0, conventions.CONTROL_HZ)
    out = {"fall_s": fall_t, "horizon_s": horizon_t if horizon_t is not None else steps / conventions.CONTROL_HZ,
           "joint_err_1s": float(np.mean(joint_err[first])), "root_err_1s": float(np.mean(root_err[first])),
           "seconds": seconds,
           "yaw_change_deg": float(np.degrees(heading(data.qpos[idx.root_qpos + 3:idx.root_qpos + 7])
                                              - heading(clip.qpos[0, 3:7])))}
    if seat_center is not None:
        out["seat_dist"] = float(np.linalg.norm(data.qpos[idx.root_qpos:idx.root_qpos + 3] - seat_center))
        pelvis = int(idx.pelvis_geoms[0])
        out["pelvis_on_seat"] = any({int(c.geom1), int(c.geom2)} & chair_geoms and pelvis in (c.geom1, c.geom2)
                                    for c in data.contact[: data.ncon])
    return out


def main() -> str:
    """Track every clip; the markdown section."""
    rows = []
    t0 = time.perf_counter()
    for name in CLIP_NAMES:
        clip = load_clip(name)
        if name == "sit":
            spec, center, yaw = _chair_scene()
            clip = place_clip(clip, center[0], center[1], yaw, anchor=-1)
            res = track(clip, spec, clip.duration + _HOLD_SECONDS, seat_center=center)
        else:
            seconds = _WALK_SECONDS if clip.loop else clip.duration + _HOLD_SECONDS
            res = track(clip, floor_spec(), seconds)
        rows.append((name, clip, res))
    wall = time.perf_counter() - t0
    lines = ["## Open-loop tracking of the reference clips", "",
             f"Command: `{_COMMAND}` ({wall:.0f} s wall). PD targets = reference joint angles at 60 Hz, 4 physics "
             "steps each, root free, no policy; start on the clip's first frame. Fall: pelvis < 0.5 m or torso "
             "tilt 60 deg beyond the reference's. Horizon: first time the mean joint error exceeds 0.15 rad or the pelvis is 0.25 m "
             "off the reference.", "",
             "| clip | clip length (s) | ran (s) | fell at (s) | horizon (s) | joint err 1st s (rad) | "
             "pelvis err 1st s (m) | heading change (deg) | sit: pelvis-seat (m) | sit: pelvis on seat |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, clip, r in rows:
        fell = "-" if r["fall_s"] is None else f"{r['fall_s']:.2f}"
        seat = f"{r['seat_dist']:.3f}" if "seat_dist" in r else "-"
        on = ("yes" if r["pelvis_on_seat"] else "no") if "pelvis_on_seat" in r else "-"
        lines.append(f"| {name} | {clip.duration:.2f} | {r['seconds']:.1f} | {fell} | {r['horizon_s']:.2f} | "
                     f"{r['joint_err_1s']:.3f} | {r['root_err_1s']:.3f} | {r['yaw_change_deg']:.1f} | {seat} | {on} |")
    lines += ["", "### Kinematic checks of the clips", "",
              "Same command. Contact: a sole corner within 1 cm of the floor; a step is one contact phase; "
              "CoM margin: signed distance of the centre of mass inside the feet's support polygon, over the "
              "frames before the pelvis meets the 0.45 m seat (sit only).", "",
              "| clip | frames | contact phases | max slide per step (cm) | max slide per frame (cm) | "
              "max penetration (cm) | min CoM margin (cm) | pelvis meets seat (s) |",
              "|---|---|---|---|---|---|---|---|"]
    for name, clip, _ in rows:
        c = check_clip(load_clip(name), seat_height=0.45 if name == "sit" else None, check_com=name == "sit")
        com = "-" if c.min_com_margin is None else f"{100 * c.min_com_margin:.1f}"
        seat = "-" if c.seat_contact_time is None else f"{c.seat_contact_time:.2f}"
        lines.append(f"| {name} | {clip.n_frames} | {c.steps} | {100 * c.max_slide_per_step:.2f} | "
                     f"{100 * c.max_slide_per_frame:.2f} | {100 * c.max_penetration:.2f} | {com} | {seat} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    from benchmarks.run import write_section
    text = main()
    write_section("tracking", text)
    print(text)
