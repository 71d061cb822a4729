"""Render speed at 640x480: scenesit's moderngl renderer vs MuJoCo's ``mujoco.Renderer``.

Same scene in the same run: the bundled default room (``scenes/default/scene.xml`` when it
exists, else procedural room 0 from ``scenesit.synth.generate_room`` as a vertex-coloured
``room_visual`` mesh with ``wall_*`` boxes), one humanoid playing the walk clip, the auto
camera. Each renderer is timed rendering alone and rendering plus H.264 encoding.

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

_ROOT = Path(__file__).resolve().parents[1]
_DEFAULT_SCENE = _ROOT / "scenes" / "default" / "scene.xml"
W, H, FPS, SECONDS = 640, 480, 30, 5.0
_ROOM_FACES = 50_000  # a reconstructed room mesh has about this many triangles
COMMAND = ".venv/bin/python -m benchmarks.bench_render"


def _procedural_scene(folder: Path) -> tuple[Path, list]:
    """scene.xml with room 0 as a vertex-coloured room_visual mesh, wall boxes and a humanoid."""
    import trimesh

    from scenesit.sim import add_humanoids, floor_spec
    from scenesit.synth import generate_room

    room = generate_room(0)
    (folder / "meshes").mkdir(parents=True)
    mesh = room.mesh()
    verts, faces, colors = mesh.vertices, mesh.faces, mesh.visual.vertex_colors
    while len(faces) < _ROOM_FACES:  # as many triangles as a reconstructed room mesh
        verts, faces, attrs = trimesh.remesh.subdivide(verts, faces, vertex_attributes={"color": colors})
        colors = np.round(attrs["color"]).astype(np.uint8)  # subdivide averages into floats
    mesh = trimesh.Trimesh(verts, faces, vertex_colors=colors, process=False)
    mesh.export(folder / "meshes" / "room_visual.obj")  # OBJ: MuJoCo 4 has no PLY decoder
    spec = floor_spec()
    spec.meshdir = str(folder / "meshes")
    spec.add_mesh(name="room_visual", file="room_visual.obj")
    g = spec.worldbody.add_geom(name="room_visual", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="room_visual",
                                group=2, contype=0, conaffinity=0)
    g.rgba = [1, 1, 1, 1]
    hx, hy, h, t = room.size[0] / 2, room.size[1] / 2, room.wall_height, 0.05
    walls = [([hx + t, 0, h / 2], [t, hy, h / 2]), ([-hx - t, 0, h / 2], [t, hy, h / 2]),
             ([0, hy + t, h / 2], [hx, t, h / 2]), ([0, -hy - t, h / 2], [hx, t, h / 2])]
    for k, (pos, size) in enumerate(walls):
        spec.worldbody.add_geom(name=f"wall_{k}", type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos, size=size,
                                rgba=[0.85, 0.83, 0.8, 1])
    add_humanoids(spec, 1)
    spec.compile()
    path = folder / "scene.xml"
    path.write_text(spec.to_xml())
    return path, room.seats


def _scene(folder: Path) -> tuple[Path, list, str]:
    """(scene.xml, seats, description): the default room if bundled, else the procedural one."""
    if _DEFAULT_SCENE.is_file():
        from scenesit.schema import SeatsDocument

        seats_file = _DEFAULT_SCENE.parent / "seats.json"
        seats = SeatsDocument.load(seats_file).seats if seats_file.is_file() else []
        return _DEFAULT_SCENE, seats, "scenes/default"
    path, seats = _procedural_scene(folder)
    return path, seats, ("procedural room 0 (scenesit.synth.generate_room(0), subdivided to "
                         f">= {_ROOM_FACES} faces; scenes/default not built yet)")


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
        scene, seats, scene_name = _scene(tmp)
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
            t = time.perf_counter()
            for q, c in zip(qpos, cams):
                r.render(q, c, out=frame)
            ours_render = n / (time.perf_counter() - t)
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
            t = time.perf_counter()
            for q in qpos:
                mj_frame(q)
            mj_render = n / (time.perf_counter() - t)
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
        f"Scene: {scene_name}; {triangles} triangles drawn by scenesit; one humanoid walking "
        f"(walk clip), {n} frames ({SECONDS:g} s at {FPS} fps), auto camera. GL: {gl}. "
        f"Load average before/after: {load0:.2f}/{load1:.2f} (the machine is shared).", "",
        "| renderer | render only (frames/s) | render + H.264 encode (frames/s) |",
        "|---|---|---|",
        f"| scenesit.render (moderngl, shadows, grid) | {ours_render:.1f} | {ours_video:.1f} |",
        f"| mujoco.Renderer (MUJOCO_GL=egl) | {mj_render:.1f} | {mj_video:.1f} |", "",
        f"Target: >= 30 frames/s with encoding: scenesit {verdict} it in this run "
        f"({ours_video:.1f} frames/s).", ""])


if __name__ == "__main__":
    from benchmarks.run import write_section

    write_section("render", main())
