"""Render speed at 640x480: scenesit's moderngl renderer vs MuJoCo's ``mujoco.Renderer``.

Same scene in the same run: the bundled default room as ``build-scene`` makes it from
``scenes/default/scan.ply`` (its reconstructed, vertex-coloured room mesh, furniture hulls,
walls, detected seats), and one humanoid playing the walk clip; the auto camera. Each renderer is timed rendering alone
and rendering plus H.264 encoding.

    .venv/bin/python -m benchmarks.bench_render
"""
from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

_ROOM = Path(__file__).resolve().parents[1] / "scenes" / "default"
W, H, FPS, SECONDS = 640, 480, 30, 5.0
COMMAND = ".venv/bin/python -m benchmarks.bench_render"


def _scene(folder: Path) -> tuple[Path, list, int]:
    """(scene.xml, seats, room faces): the default room's scene as `scenesit build-scene` makes
    it from scenes/default/scan.ply (reconstructed room mesh, hulls, walls), plus one humanoid."""
    from scenesit.pipeline import build_scene
    from scenesit.sim import add_humanoids, load_scene

    spec, seats = load_scene(build_scene(_ROOM / "scan.ply", folder / "scene"))
    add_humanoids(spec, 1)
    model = spec.compile()
    path = folder / "scene.xml"
    path.write_text(spec.to_xml())  # load_scene's meshdir is absolute: this file loads from here
    room = model.mesh("room_visual")
    return path, seats.seats, int(room.facenum[0])


def _walk(model: mujoco.MjModel) -> np.ndarray:
    """(F, nq) frames: the first humanoid plays the walk clip for SECONDS at FPS."""
    from scenesit.motion.library import load_clip
    from scenesit.motion.playback import place_clip
    from scenesit.sim import HumanoidIndex

    idx = HumanoidIndex.from_model(model, "h0_")
    clip = place_clip(load_clip("walk"), -1.5, -0.5, 0.3)
    q = np.tile(model.qpos0, (int(SECONDS * FPS), 1))
    for k in range(len(q)):
        frame = clip.sample(k / FPS)
        q[k, idx.root_qpos:idx.root_qpos + 7] = frame[:7]
        q[k, idx.qpos] = frame[7:]
    return q


def _mujoco_camera(cam) -> mujoco.MjvCamera:
    """MuJoCo's free camera equal to a scenesit Camera (same eye, target)."""
    eye, target = np.asarray(cam.eye), np.asarray(cam.target)
    fwd = target - eye
    dist = float(np.linalg.norm(fwd))
    fwd /= dist
    out = mujoco.MjvCamera()
    out.type = mujoco.mjtCamera.mjCAMERA_FREE
    out.lookat[:] = target
    out.distance = dist
    out.azimuth = float(np.degrees(np.arctan2(fwd[1], fwd[0])))
    out.elevation = float(np.degrees(np.arcsin(fwd[2])))
    return out


def main() -> str:
    """Measure and return the markdown section."""
    from scenesit.render import Renderer, camera_path, render_video
    from scenesit.render.timeline import action_extent
    from scenesit.render.video import video_writer

    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scene, seats, room_faces = _scene(tmp)
        model = mujoco.MjModel.from_xml_path(str(scene))
        qpos = _walk(model)
        extent = action_extent(model, qpos, seats)
        cams = camera_path("auto", len(qpos), extent, W / H, FPS)
        n = len(qpos)

        with Renderer(model, W, H, model_path=scene, seats=seats) as r:
            r.fit_shadow(extent.points)
            triangles = r.triangles
            frame = np.empty((H, W, 3), np.uint8)
            r.render(qpos[0], cams[0], out=frame)  # warm-up (shader compile)
            t, cpu = time.perf_counter(), time.process_time()
            for q, c in zip(qpos, cams):
                r.render(q, c, out=frame)
            ours_render, ours_cpu = n / (time.perf_counter() - t), (time.process_time() - cpu) / n
        result = render_video(model, qpos, cams, tmp / "ours.mp4", fps=FPS, size=(W, H), model_path=scene,
                              seats=seats, shadow_points=extent.points, progress=False)
        ours_video = result.render_fps

        model.vis.global_.fovy = cams[0].fovy
        mjcam = _mujoco_camera(cams[0])
        data = mujoco.MjData(model)
        with mujoco.Renderer(model, H, W) as mj:
            def mj_frame(q):
                data.qpos[:] = q
                mujoco.mj_kinematics(model, data)
                mj.update_scene(data, camera=mjcam)
                return mj.render()

            mj_frame(qpos[0])
            t, cpu = time.perf_counter(), time.process_time()
            for q in qpos:
                mj_frame(q)
            mj_render, mj_cpu = n / (time.perf_counter() - t), (time.process_time() - cpu) / n
            t = time.perf_counter()
            with video_writer(tmp / "mujoco.mp4", W, H, FPS) as sink:
                for q in qpos:
                    sink.write(mj_frame(q))
            mj_video = n / (time.perf_counter() - t)
    load1 = os.getloadavg()[0]
    from scenesit.render import create_context

    ctx = create_context()
    gl = ctx.info["GL_RENDERER"]
    ctx.release()
    verdict = "meets" if ours_video >= 30 else "misses"
    return "\n".join([
        "## Render speed (640x480)", "",
        f"Command: `{COMMAND}`", "",
        f"Scene: the default room as `scenesit build-scene scenes/default/scan.ply` makes it (reconstructed "
        f"room mesh of {room_faces} faces, furniture hulls, walls; {triangles} triangles drawn in all), "
        f"its {len(seats)} seats marked, one humanoid walking "
        f"(walk clip), {n} frames ({SECONDS:g} s at {FPS} fps), auto camera. GL: {gl}. "
        f"Load average before/after: {load0:.2f}/{load1:.2f} (the machine is shared).", "",
        "| renderer | render only (frames/s) | render + H.264 encode (frames/s) | CPU per rendered frame (ms) |",
        "|---|---|---|---|",
        f"| scenesit.render (moderngl, shadows, grid) | {ours_render:.1f} | {ours_video:.1f} | {1000 * ours_cpu:.1f} |",
        f"| mujoco.Renderer (MUJOCO_GL=egl) | {mj_render:.1f} | {mj_video:.1f} | {1000 * mj_cpu:.1f} |", "",
        "CPU per frame: process CPU time (all threads, llvmpipe's included) of the render-only loop, "
        "divided by frames; it depends less on other jobs sharing the cores than frames/s does.", "",
        f"Target: >= 30 frames/s with encoding: scenesit {verdict} it in this run "
        f"({ours_video:.1f} frames/s).", ""])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("render", main())
