"""The offscreen renderer: a MuJoCo model's geoms drawn with moderngl on a headless context.

Static geoms (welded to the world) are baked once into one world-space vertex buffer, with
their shadow map rendered once; moving geoms (humanoids, free furniture) share one vertex
buffer in geom frames, posed each frame from ``data.geom_xpos`` / ``geom_xmat`` through a
small pose texture, with their own per-frame shadow map. One directional light with
hardware PCF shadows, an ambient term, grid lines on planes, seats marked by discs with an
arrow along their forward direction. Walls named ``wall_*`` (boxes) define cut planes at
their inner faces: while the camera is outside a wall, everything on or beyond it (the wall
box and the room mesh's own wall alike) is cut away (a dollhouse view); walls never shade
the room (they are cut from the shadow map). With a ``room_visual`` mesh present (drawn with
its file's vertex colours), the static furniture's collision hulls (groups 0/1) and the wall
boxes are hidden, since the room mesh shows them, and planes sit 5 mm under its floor.
The moving geoms' shadow map follows them in a tight box, so it stays small and sharp.
"""
from __future__ import annotations

import contextlib
import logging
import os
from dataclasses import dataclass, field
from typing import Iterator

import mujoco
import numpy as np

from scenesit.errors import InputError
from scenesit.render import geometry, shaders
from scenesit.render.camera import Camera
from scenesit.render.context import create_context
from scenesit.schema import Seat

_LOG = logging.getLogger(__name__)

ROOM_VISUAL = "room_visual"
"""Name of the vertex-coloured visual room mesh geom of a scene."""
_WALL_PREFIX = "wall_"
_MAX_CUTS = 8  # size of the shader's cut-plane array (GL guarantees 8 clip distances)
_GL_CLIP_DISTANCE0 = 0x3000
_PLANE_DROP = 0.005  # metres: planes drawn this far below a room_visual mesh's floor
_VISIBLE_GROUPS = 3  # groups 0, 1, 2 are drawn, as in MuJoCo's viewer by default
_VERTEX_FORMAT = ("3f 3f 3f 1f", "in_pos", "in_normal", "in_color", "in_aux")
_MAX_SIZE = 8192  # pixels per side


@dataclass(frozen=True)
class RenderParams:
    """Look and cost of the renderer."""

    samples: int = 0  # MSAA samples (0: none; 4 doubles the fragment cost on llvmpipe)
    shadow_size: int = 1024  # pixels per side of the static shadow map (rendered once)
    moving_shadow_size: int = 512  # pixels per side of the moving geoms' map (every frame, tight box)
    light_dir: tuple[float, float, float] = (0.45, 0.3, -1.0)  # direction light travels, world frame
    ambient: float = 0.55
    diffuse: float = 0.6
    background: tuple[float, float, float] = (0.82, 0.86, 0.91)  # linear RGB in [0, 1]
    hide_hulls: bool = True  # hide static furniture hulls when a room_visual mesh exists
    seat_radius: float = 0.12  # metres, the disc marking a seat
    tessellation: geometry.TessellationParams = field(default_factory=geometry.TessellationParams)


def check_size(width: int, height: int) -> tuple[int, int]:
    """Validate an image size in pixels; return it as ints.

    Raises:
        InputError: a side is not a positive integer up to 8192.
    """
    try:
        w, h = int(width), int(height)
    except (TypeError, ValueError):
        raise InputError(f"image size should be two integers: got {width!r}x{height!r}") from None
    if not (0 < w <= _MAX_SIZE and 0 < h <= _MAX_SIZE):
        raise InputError(f"image size should be 1-{_MAX_SIZE} pixels per side: got {w}x{h}")
    return w, h


class Renderer:
    """Renders poses of one MuJoCo model to (H, W, 3) uint8 images.

    Use as a context manager, or call ``close()``::

        with Renderer(model, 640, 480) as r:
            image = r.render(qpos, camera)
    """

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480, *,
                 model_path: str | os.PathLike | None = None, seats: list[Seat] = (),
                 params: RenderParams = RenderParams(), backend: str | None = None) -> None:
        """Build the GPU resources for ``model``.

        Args:
            model: the compiled model.
            width, height: image size in pixels.
            model_path: the MJCF file ``model`` came from, to read mesh files' vertex colours.
            seats: seats to mark (world frame).
            params: look and cost settings.
            backend: GL backend (see ``context.create_context``).

        Raises:
            InputError: bad size. BackendError: no headless OpenGL.
        """
        self.width, self.height = check_size(width, height)
        self.model = model
        self.params = params
        self._data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, self._data)
        self._ctx = create_context(backend)
        self._released = False
        try:
            with self._ctx:  # current on this thread while we build (other GL users may exist)
                self._build(model_path, list(seats))
        except BaseException:
            self.close()
            raise

    # --- set-up -------------------------------------------------------------------------

    def _build(self, model_path, seats: list[Seat]) -> None:
        files = geometry.mesh_files(model_path) if model_path else {}
        world, moving = self._bake(files, seats)
        self.triangles = len(world.faces) + len(moving.faces)
        _LOG.info("renderer: %d static, %d moving triangles", len(world.faces), len(moving.faces))
        self._upload(world, moving)
        self._make_targets()
        self._world_bounds = _bounds(world.positions[world.kind != geometry.GRID])
        self._set_uniforms()
        self.fit_shadow(np.zeros((0, 3)))

    def _bake(self, files: dict, seats: list[Seat]) -> tuple[geometry.TriMesh, geometry.TriMesh]:
        """(static geoms and seat marks in the world frame, moving geoms in geom frames)."""
        p = self.params
        static, self._dynamic_ids, self._cuts = self._classify()
        has_room = any(self.model.geom(g).name == ROOM_VISUAL for g in static)
        static_meshes = []
        # Planes last: where the room and furniture already cover them, early depth tests skip them.
        static.sort(key=lambda g: self.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE)
        for g in static:
            mesh = geometry.geom_mesh(self.model, g, files, p.tessellation)
            if mesh is not None:
                rot = self._data.geom_xmat[g].reshape(3, 3)
                pos = self._data.geom_xpos[g].copy()
                if has_room and self.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                    pos -= rot[:, 2] * _PLANE_DROP  # under the room mesh's own floor: no z-fighting
                static_meshes.append(mesh.transformed(rot, pos))
        static_meshes += [_seat_marker(s, p.seat_radius) for s in seats]
        world = geometry.concatenate(static_meshes)
        dyn = []
        for slot, g in enumerate(self._dynamic_ids):
            mesh = geometry.geom_mesh(self.model, g, files, p.tessellation)
            if mesh is not None:
                mesh.kind[:] = slot  # the vertex's pose slot
                dyn.append(mesh)
        return world, geometry.concatenate(dyn)

    def _upload(self, world: geometry.TriMesh, moving: geometry.TriMesh) -> None:
        """Compile the programs; vertex arrays of both meshes for each program that draws them."""
        ctx = self._ctx
        programs = {}
        for name, defines in {"static": (), "static_cut": ("CUT",), "dynamic": ("DYNAMIC",),
                              "static_shadow": ("SHADOW", "CUT"), "dynamic_shadow": ("DYNAMIC", "SHADOW")}.items():
            frag = shaders.FRAGMENT_DEPTH if "SHADOW" in defines else shaders.FRAGMENT_LIT
            programs[name] = ctx.program(vertex_shader=shaders.source(shaders.VERTEX, *defines),
                                         fragment_shader=shaders.source(frag, *defines))
        self._programs = programs
        self._vaos = {}
        for kind, mesh in (("static", world), ("dynamic", moving)):
            if len(mesh.faces) == 0:
                continue
            vbo = ctx.buffer(np.hstack([mesh.positions, mesh.normals, mesh.colors, mesh.kind[:, None]])
                             .astype("f4").tobytes())
            ibo = ctx.buffer(mesh.faces.astype("u4").tobytes())
            for suffix in ("", "_shadow") + (("_cut",) if kind == "static" else ()):
                prog = programs[kind + suffix]
                attrs = [a for a in _VERTEX_FORMAT[1:] if a in prog]
                fmt = " ".join(f if a in prog else f[0] + "x4" for f, a in
                               zip(_VERTEX_FORMAT[0].split(), _VERTEX_FORMAT[1:]))
                self._vaos[kind + suffix] = ctx.vertex_array(prog, [(vbo, fmt, *attrs)], index_buffer=ibo)

    def _make_targets(self) -> None:
        """The pose texture, the two shadow maps and the colour framebuffer(s)."""
        import moderngl

        ctx, p = self._ctx, self.params
        n_slots = max(len(self._dynamic_ids), 1)
        self._poses = ctx.texture((3, n_slots), 4, dtype="f4")
        self._poses.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._shadow_tex, self._shadow_fbo = {}, {}
        for kind, side in (("static", p.shadow_size), ("dynamic", p.moving_shadow_size)):
            tex = ctx.depth_texture((side, side))
            tex.compare_func = "<="
            tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
            tex.repeat_x = tex.repeat_y = False
            self._shadow_tex[kind], self._shadow_fbo[kind] = tex, ctx.framebuffer(depth_attachment=tex)
        size = (self.width, self.height)
        self._fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer(size, 3)],
                                    depth_attachment=ctx.depth_renderbuffer(size))
        self._msaa = None
        if p.samples > 0:
            self._msaa = ctx.framebuffer(color_attachments=[ctx.renderbuffer(size, 3, samples=p.samples)],
                                         depth_attachment=ctx.depth_renderbuffer(size, samples=p.samples))

    def _classify(self) -> tuple[list[int], list[int], np.ndarray]:
        """Split drawn geoms into static and moving ones; the walls' cut planes.

        Returns:
            static geom ids, moving geom ids, (k, 4) float64 planes (n, w) with n.x + w = 0
            on each wall's inner face and n pointing into the room.
        """
        m, d = self.model, self._data
        names = [m.geom(g).name for g in range(m.ngeom)]
        has_room = ROOM_VISUAL in names
        static, moving, walls = [], [], []
        for g in range(m.ngeom):
            if m.geom_group[g] >= _VISIBLE_GROUPS or geometry.geom_color(m, g)[3] <= 0:
                continue
            is_static = m.body_weldid[m.geom_bodyid[g]] == 0
            if (is_static and has_room and self.params.hide_hulls and names[g] != ROOM_VISUAL
                    and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH and m.geom_group[g] <= 1):
                continue
            if is_static and names[g].startswith(_WALL_PREFIX) and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                walls.append(g)
                if has_room and self.params.hide_hulls:
                    continue  # the room mesh shows the walls; the box only gives the cut plane
            (static if is_static else moving).append(g)
        # The room's middle: centre of the static geoms other than planes (walls included).
        solid = [g for g in static + walls if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE]
        middle = (d.geom_xpos[solid].min(0) + d.geom_xpos[solid].max(0)) / 2 if solid else np.zeros(3)
        cuts = []
        for g in walls[:_MAX_CUTS]:
            thin = int(np.argmin(m.geom_size[g]))
            axis = d.geom_xmat[g].reshape(3, 3)[:, thin]
            inward = axis if np.dot(middle - d.geom_xpos[g], axis) >= 0 else -axis
            inner = d.geom_xpos[g] + inward * m.geom_size[g][thin]
            cuts.append([*inward, -float(np.dot(inward, inner))])
        if len(walls) > _MAX_CUTS:
            _LOG.warning("%d walls: only the first %d are cut away for the view", len(walls), _MAX_CUTS)
        return static, moving, np.array(cuts, float).reshape(-1, 4)

    def _set_uniforms(self) -> None:
        p = self.params
        light = np.asarray(p.light_dir, float)
        self._light = light / np.linalg.norm(light)
        for prog in self._programs.values():
            _set(prog, "u_shadow_static", 0)
            _set(prog, "u_shadow_dynamic", 1)
            _set(prog, "u_poses", 2)
            _set(prog, "u_light_dir", tuple(self._light))
            _set(prog, "u_background", tuple(p.background))
            _set(prog, "u_ambient", p.ambient)
            _set(prog, "u_diffuse", p.diffuse)
        _set_cuts(self._programs["static_shadow"], self._cuts)  # walls cast no shadow

    def fit_shadow(self, points: np.ndarray) -> None:
        """Fit the light's orthographic box to the static scene plus ``points`` ((k, 3) world, metres).

        Call with the humanoids' track so their shadows stay inside the shadow maps; the
        static shadow map is re-rendered.
        """
        pts = [np.asarray(points, float).reshape(-1, 3), self._data.geom_xpos[self._dynamic_ids].reshape(-1, 3)]
        if self._world_bounds is not None:
            pts.append(self._world_bounds)
        lo, hi = _bounds(np.concatenate(pts) if sum(len(x) for x in pts) else np.zeros((1, 3)))
        lo, hi = lo - 1.0, hi + np.array([1.0, 1.0, 2.0])
        lo[2] = min(lo[2], -0.1)
        center = (lo + hi) / 2
        radius = float(np.linalg.norm(hi - lo)) / 2
        light_cam = Camera(eye=tuple(center - self._light * 2 * radius), target=tuple(center))
        # Orthographic box: the light camera stands 2r back, depth 0..4r maps to NDC -1..1.
        ortho = np.diag([1 / radius, 1 / radius, -1 / (2 * radius), 1.0])
        ortho[2, 3] = -1.0
        self._light_view, self._light_radius = light_cam.view_matrix(), radius
        light_vp = ortho @ self._light_view
        with self._ctx:
            for prog in (self._programs["static"], self._programs["static_cut"], self._programs["dynamic"]):
                _set(prog, "u_light_vp", _mat(light_vp))
                _set(prog, "u_normal_offset", 2.5 * (2 * radius) / self.params.shadow_size)
            _set(self._programs["static_shadow"], "u_shadow_vp", _mat(light_vp))
            self._draw_shadow("static")

    def _fit_moving_shadow(self, data: mujoco.MjData) -> np.ndarray:
        """(4, 4) light view-projection whose window just holds the moving geoms (depth as static)."""
        ids = self._dynamic_ids
        pts = np.c_[data.geom_xpos[ids], np.ones(len(ids))] @ self._light_view[:3].T if ids else np.zeros((1, 3))
        reach = self.model.geom_rbound[ids] if ids else np.zeros(1)
        lo, hi = (pts[:, :2] - reach[:, None]).min(0), (pts[:, :2] + reach[:, None]).max(0)
        center, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 0.1) + 0.05
        r = self._light_radius
        ortho = np.diag([1 / half, 1 / half, -1 / (2 * r), 1.0])
        ortho[:2, 3] = -center / half
        ortho[2, 3] = -1.0
        return ortho @ self._light_view

    def _draw_shadow(self, kind: str) -> None:
        import moderngl

        # Both faces go into the depth map: thin and one-sided surfaces still cast shadows.
        self._ctx.disable(moderngl.CULL_FACE)
        self._ctx.enable(moderngl.DEPTH_TEST)
        fbo = self._shadow_fbo[kind]
        fbo.use()
        fbo.clear(depth=1.0)
        if kind in self._vaos:
            self._poses.use(location=2)
            with _clipping(self._ctx, kind == "static"):
                self._vaos[kind + "_shadow"].render()

    # --- per frame ----------------------------------------------------------------------

    def render(self, state: np.ndarray | mujoco.MjData, camera: Camera, *,
               out: np.ndarray | None = None) -> np.ndarray:
        """Render one pose.

        Args:
            state: (nq,) float64 qpos (kinematics is run here), or an ``MjData`` whose
                kinematics is already computed (e.g. after ``mj_forward`` or ``mj_step``).
            camera: the view.
            out: optional (H, W, 3) uint8 array to write into.

        Returns:
            (H, W, 3) uint8 RGB image, row 0 at the top.

        Raises:
            InputError: ``state`` does not fit the model; ``out`` has the wrong shape.
        """
        data = self._pose(state)
        if out is not None and (out.shape != (self.height, self.width, 3) or out.dtype != np.uint8):
            raise InputError(f"`out` should be a ({self.height}, {self.width}, 3) uint8 array: got "
                             f"{out.shape} {out.dtype}")
        with self._ctx:  # make our context current: MuJoCo's renderer may share the thread
            raw = self._draw(data, camera)
        image = raw.reshape(self.height, self.width, 3)[::-1]
        if out is None:
            return image.copy()
        np.copyto(out, image)
        return out

    def _draw(self, data: mujoco.MjData, camera: Camera) -> np.ndarray:
        """All passes of one frame; returns the (H * W * 3,) uint8 pixels, bottom row first."""
        import moderngl

        ctx = self._ctx
        self._upload_poses(data)
        moving_vp = self._fit_moving_shadow(data)
        _set(self._programs["dynamic_shadow"], "u_shadow_vp", _mat(moving_vp))
        self._draw_shadow("dynamic")
        ctx.enable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        target = self._msaa or self._fbo
        target.use()
        target.clear(*self.params.background, 1.0, depth=1.0)
        near, far, fade = self._depth_range(camera)
        view_proj = camera.projection_matrix(self.width / self.height, near, far) @ camera.view_matrix()
        eye = np.append(np.asarray(camera.eye, float), 1.0)
        active = self._cuts[self._cuts @ eye < 0]  # walls the camera stands outside of
        static = "static_cut" if len(active) else "static"
        _set_cuts(self._programs[static], active)
        for prog in (self._programs[static], self._programs["dynamic"]):
            _set(prog, "u_light_vp_dyn", _mat(moving_vp))
            _set(prog, "u_normal_offset_dyn", 2.5 * 2 / (moving_vp[0, 0] * self.params.moving_shadow_size))
            _set(prog, "u_view_proj", _mat(view_proj))
            _set(prog, "u_eye", tuple(float(v) for v in camera.eye))
            _set(prog, "u_fade_start", fade[0])
            _set(prog, "u_fade_end", fade[1])
        self._shadow_tex["static"].use(location=0)
        self._shadow_tex["dynamic"].use(location=1)
        self._poses.use(location=2)
        for kind in ("dynamic", static):  # people first: they hide much of the room behind them
            if kind in self._vaos:
                with _clipping(ctx, kind == "static_cut"):
                    self._vaos[kind].render()
        if self._msaa is not None:
            ctx.copy_framebuffer(self._fbo, self._msaa)
        return np.frombuffer(self._fbo.read(components=3, alignment=1), np.uint8)

    def _pose(self, state) -> mujoco.MjData:
        if isinstance(state, mujoco.MjData):
            return state
        qpos = np.asarray(state, np.float64).reshape(-1)
        if qpos.shape != (self.model.nq,):
            raise InputError(f"qpos should have the model's nq = {self.model.nq} values: got {qpos.size}")
        self._data.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, self._data)
        return self._data

    def _upload_poses(self, data: mujoco.MjData) -> None:
        ids = self._dynamic_ids
        if not ids:
            return
        poses = np.zeros((len(ids), 3, 4), np.float32)
        poses[:, :, :3] = data.geom_xmat[ids].reshape(-1, 3, 3)
        poses[:, :, 3] = data.geom_xpos[ids]
        self._poses.write(poses.tobytes())

    def _depth_range(self, camera: Camera) -> tuple[float, float, tuple[float, float]]:
        """Near and far clip distances and the fade band, metres, from the scene's extent."""
        eye = np.asarray(camera.eye, float)
        pts = [self._data.geom_xpos[self._dynamic_ids].reshape(-1, 3), np.asarray([camera.target])]
        if self._world_bounds is not None:
            pts.append(self._world_bounds)
        lo, hi = _bounds(np.concatenate(pts))
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        reach = float(np.max(np.linalg.norm(corners - eye, axis=1)))
        fade = (reach + 1.0, reach + 10.0)
        return 0.03, fade[1] + 1.0, fade

    # --- lifecycle ----------------------------------------------------------------------

    def close(self) -> None:
        """Free the GL context and everything in it (safe to call twice)."""
        if not self._released:
            self._released = True
            self._ctx.release()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _seat_marker(seat: Seat, radius: float) -> geometry.TriMesh:
    """A flat disc on the seat centre plus an arrow along its forward direction (world frame)."""
    n = 24
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    fwd = seat.forward
    side = np.array([-fwd[1], fwd[0], 0.0])
    lift = seat.center + np.array([0, 0, 0.015])  # above the seat surface: no z-fighting
    ring = lift + radius * (np.cos(phi)[:, None] * fwd + np.sin(phi)[:, None] * side)
    arrow = np.array([lift + fwd * radius * 2.2, lift + fwd * radius * 0.9 + side * radius * 0.6,
                      lift + fwd * radius * 0.9 - side * radius * 0.6])
    pos = np.concatenate([[lift], ring, arrow])
    faces = [[0, 1 + i, 1 + (i + 1) % n] for i in range(n)] + [[n + 1, n + 2, n + 3]]
    color = np.tile([0.1, 0.75, 0.3], (len(pos), 1))
    color[n + 1:] = (0.95, 0.55, 0.1)
    return geometry.TriMesh.build(pos, np.tile([0, 0, 1.0], (len(pos), 1)), faces, color)


def _bounds(points: np.ndarray) -> np.ndarray | None:
    """(2, 3) min and max of (k, 3) points, or None when empty."""
    points = np.asarray(points, float).reshape(-1, 3)
    return None if len(points) == 0 else np.stack([points.min(0), points.max(0)])


def _mat(m: np.ndarray) -> tuple[float, ...]:
    """A row-major (4, 4) matrix as GLSL's column-major 16 floats."""
    return tuple(float(v) for v in np.asarray(m).T.reshape(-1))


@contextlib.contextmanager
def _clipping(ctx, enabled: bool) -> Iterator[None]:
    """Enable the cut planes' clip distances around a draw call (only CUT programs write them)."""
    if enabled:
        for i in range(_MAX_CUTS):
            ctx.enable_direct(_GL_CLIP_DISTANCE0 + i)
    try:
        yield
    finally:
        if enabled:
            for i in range(_MAX_CUTS):
                ctx.disable_direct(_GL_CLIP_DISTANCE0 + i)


def _set_cuts(prog, planes: np.ndarray) -> None:
    """Load (k, 4) cut planes into a CUT program."""
    padded = np.zeros((_MAX_CUTS, 4))
    padded[:len(planes)] = planes
    _set(prog, "u_cuts", [tuple(float(v) for v in row) for row in padded])
    _set(prog, "u_n_cuts", len(planes))


def _set(prog, name: str, value) -> None:
    """Set a uniform if the program uses it (GLSL drops unused uniforms)."""
    if name in prog:
        prog[name].value = value
