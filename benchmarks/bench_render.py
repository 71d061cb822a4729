"""Render speed at 640x480: scenesit's moderngl renderer vs MuJoCo's ``mujoco.Renderer``.

Same scene in the same run: the bundled default room (``scenes/default/room.ply``, its
vertex-coloured mesh, subdivided to as many triangles as a reconstructed room mesh has) as
the ``room_visual`` geom, ``wall_*`` boxes along its walls, its seats (``truth.json``), and
one humanoid playing the walk clip; the auto camera. Each renderer is timed rendering alone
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
_ROOM_FACES = 50_000  # a reconstructed room mesh has about this many triangles
_WALL_THICKNESS = 0.1  # metres, the procedural rooms' walls (synth.LayoutParams)
COMMAND = ".venv/bin/python -m benchmarks.bench_render"


def _scene(folder: Path) -> tuple[Path, list, int]:
    """(scene.xml, seats, room faces): the default room as room_visual, walls, one humanoid."""
    import trimesh

    from scenesit.schema import SeatsDocument
    from scenesit.sim import add_humanoids, floor_spec

    mesh = trimesh.load(_ROOM / "room.ply", process=False, force="mesh")
    verts, faces, colors = mesh.vertices, mesh.faces, mesh.visual.vertex_colors
    while len(faces) < _ROOM_FACES:
        verts, faces, attrs = trimesh.remesh.subdivide(verts, faces, vertex_attributes={"color": colors})
        colors = np.round(attrs["color"]).astype(np.uint8)  # subdivide averages into floats
    (folder / "meshes").mkdir(parents=True)
    trimesh.Trimesh(verts, faces, vertex_colors=colors, process=False).export(folder / "meshes" / "room_visual.obj")
    spec = floor_spec()
    spec.meshdir = str(folder / "meshes")
    spec.add_mesh(name="room_visual", file="room_visual.obj")  # OBJ: MuJoCo 4 has no PLY decoder
    spec.worldbody.add_geom(name="room_visual", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="room_visual",
                            group=2, contype=0, conaffinity=0, rgba=[1, 1, 1, 1])
    (x0, y0, _), (x1, y1, h) = mesh.bounds  # outer faces of the walls
    t = _WALL_THICKNESS / 2
    cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    walls = [([x1 - t, cy, h / 2], [t, hy, h / 2]), ([x0 + t, cy, h / 2], [t, hy, h / 2]),
             ([cx, y1 - t, h / 2], [hx, t, h / 2]), ([cx, y0 + t, h / 2], [hx, t, h / 2])]
    for k, (pos, size) in enumerate(walls):
        spec.worldbody.add_geom(name=f"wall_{k}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos, size=size)
    add_humanoids(spec, 1)
    spec.compile()
    path = folder / "scene.xml"
    path.write_text(spec.to_xml())
    return path, SeatsDocument.load(_ROOM / "truth.json").seats, len(faces)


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
        f"Scene: the default room (scenes/default/room.ply subdivided to {room_faces} faces, about a "
        f"reconstructed room's size; scenesit decimates it on load and draws {triangles} triangles in all), "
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
