"""MuJoCo scene assembly with MjSpec: floor, walls, furniture hulls, the visual room mesh.

Names (others look them up): the floor plane ``floor`` (z = 0); walls ``wall_<k>``; one
body per object ``object_<id>`` with geoms ``object_<id>_hull_<k>`` (mesh assets of the same
name, files ``<name>.stl``); the visual room mesh asset and geom ``room_visual`` (group 2, no
contacts; MuJoCo loads ``room_visual.obj``, and ``room_visual.ply`` beside it keeps the input
PLY with its vertex colours for renderers; vertices in the world frame, the geom at the origin). Mesh files live in the spec's ``assets`` until
``scene_io.write_scene`` puts them in ``DIR/meshes/``, so a spec compiles before it is
written. Every geom's (contype, conaffinity) is one of ``conventions.CONTACT_*``.

Furniture is static (bodies welded to the world) unless a body is not ``static`` or
``dynamic_furniture`` frees the seating objects; a free body's mass is its ``mass``, spread
over its hulls by volume. Humanoids are added later to ``spec.worldbody`` by the sim stage.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import mujoco
import numpy as np
import trimesh

from scenesit.conventions import CONTACT_DYNAMIC, CONTACT_NONE, CONTACT_WORLD, SIM_DT, yaw_quat
from scenesit.errors import InputError
from scenesit.sim.walls import Wall

ROOM_VISUAL = "room_visual"
"""Name of the visual room mesh asset and geom; files ``meshes/room_visual.{obj,ply}``."""
VISUAL_GROUP = 2
"""Geom group of visual-only geoms."""
FURNITURE_DENSITY = {"sofa": 60.0, "default": 100.0}
"""Effective density by object kind, kg/m^3, of the solids ``mesh_from_points`` builds (which
fill the space under seats): a 0.1 m^3 chair block weighs 10 kg, a 1 m^3 sofa 60 kg."""
_MIN_HULL_VOLUME = 1e-8
"""Hulls below this volume (m^3, flat slivers) are dropped: MuJoCo rejects them."""
_FLOOR_MARGIN = 1.0
"""Metres by which the drawn floor extends past the walls."""


@dataclass
class SceneBody:
    """One piece of furniture for the scene.

    Attributes:
        name: body name, ``object_<id>``.
        kind: chair, stool, sofa, bench, table, shelf, other, ...
        hulls: convex hulls, each (k, 3) float64 vertices, world frame, metres.
        static: welded to the world (True) or a free body.
        mass: kg, used when the body is free; None: hull volume times ``FURNITURE_DENSITY``.
        seating: whether it has seats (``dynamic_furniture`` frees exactly these).
    """

    name: str
    kind: str
    hulls: list[np.ndarray] = field(default_factory=list)
    static: bool = True
    mass: float | None = None
    seating: bool = False


def furniture_mass(kind: str, volume: float) -> float:
    """Mass of a piece of furniture from its solid volume (m^3), kg."""
    return float(FURNITURE_DENSITY.get(kind, FURNITURE_DENSITY["default"]) * volume)


def build_scene_spec(bodies: Sequence[SceneBody], *, room_visual: str | Path | None = None,
                     walls: Sequence[Wall] = (), dynamic_furniture: bool = False,
                     floor_rgb: Sequence[float] | None = None,
                     model_name: str = "scenesit_scene") -> mujoco.MjSpec:
    """Assemble the scene.

    Args:
        bodies: furniture with its hulls.
        room_visual: path to the visual room mesh (.ply, vertex colours kept in the file for
            the renderer); None: no visual room mesh.
        walls: static wall boxes.
        dynamic_furniture: free the seating objects (``SceneBody.seating``).
        floor_rgb: (3,) floor colour in [0, 1] (e.g. the scan's floor); None: a neutral tone.
        model_name: the model's name.

    Returns:
        An ``mujoco.MjSpec`` that compiles; mesh files are in ``spec.assets`` (file name ->
        bytes) until written.

    Raises:
        InputError: a body has no usable hull, or the visual mesh file is missing.
    """
    spec = mujoco.MjSpec()
    spec.modelname = model_name
    spec.meshdir = "meshes"
    spec.option.timestep = SIM_DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    _set_visual(spec)
    assets: dict[str, bytes] = {}
    _add_floor(spec, walls, floor_rgb)
    for k, wall in enumerate(walls):
        geom = spec.worldbody.add_geom(name=f"wall_{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                       size=wall.half_size, pos=wall.center, quat=yaw_quat(wall.yaw),
                                       rgba=[0.85, 0.83, 0.80, 1.0])
        geom.contype, geom.conaffinity = CONTACT_WORLD
    for body in bodies:
        free = not body.static or (dynamic_furniture and body.seating)
        _add_body(spec, body, free, assets)
    if room_visual is not None:
        _add_room_visual(spec, Path(room_visual), assets)
    spec.assets = assets
    return spec


def _add_room_visual(spec: mujoco.MjSpec, path: Path, assets: dict[str, bytes]) -> None:
    """The visual room mesh: MuJoCo (4.0.1) has no PLY decoder, so it loads an OBJ copy
    (vertex colours kept as ``v x y z r g b``); the PLY itself is kept beside it for renderers."""
    if not path.is_file():
        raise InputError(f"visual room mesh not found: {path}")
    room = trimesh.load(path, force="mesh", process=False)
    if len(room.faces) == 0:
        raise InputError(f"visual room mesh {path} has no faces")
    assets[f"{ROOM_VISUAL}.ply"] = path.read_bytes()
    obj = trimesh.exchange.obj.export_obj(room, include_color=True, include_normals=False, include_texture=False)
    assets[f"{ROOM_VISUAL}.obj"] = obj.encode()
    mesh = spec.add_mesh(name=ROOM_VISUAL, file=f"{ROOM_VISUAL}.obj")
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL  # an open surface has no volume
    geom = spec.worldbody.add_geom(name=ROOM_VISUAL, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=ROOM_VISUAL,
                                   group=VISUAL_GROUP, rgba=[0.8, 0.8, 0.8, 1.0])
    geom.contype, geom.conaffinity = CONTACT_NONE


def _set_visual(spec) -> None:
    """Offscreen buffer for 720p renders, soft headlight, shadows, one light above the room."""
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.visual.quality.shadowsize = 4096
    spec.visual.headlight.ambient = [0.3, 0.3, 0.3]
    spec.visual.headlight.diffuse = [0.5, 0.5, 0.5]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.worldbody.add_light(name="sun", type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, pos=[0, 0, 4],
                             dir=[0.3, 0.2, -1.0], diffuse=[0.6, 0.6, 0.6], castshadow=True)


def _add_floor(spec, walls: Sequence[Wall], rgb: Sequence[float] | None) -> None:
    """The floor plane at z = 0, drawn a little past the walls (collision is infinite)."""
    rgb = np.array([0.53, 0.48, 0.43]) if rgb is None else np.clip(np.asarray(rgb, dtype=np.float64), 0.0, 1.0)
    if walls:
        corners = np.array([w.center[:2] for w in walls])
        reach = max(float(np.max(w.half_size[:2])) for w in walls)
        center = corners.mean(axis=0)
        half = np.max(np.abs(corners - center), axis=0) + reach + _FLOOR_MARGIN
    else:
        center, half = np.zeros(2), np.array([10.0, 10.0])
    spec.add_texture(name="floor_grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                     rgb1=np.clip(rgb + 0.02, 0, 1), rgb2=np.clip(rgb - 0.03, 0, 1))
    material = spec.add_material(name="floor", texrepeat=[1.0, 1.0], texuniform=True, reflectance=0.05,
                                 rgba=[*rgb, 1.0])
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "floor_grid"
    geom = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, material="floor",
                                   pos=[center[0], center[1], 0.0], size=[half[0], half[1], 0.05])
    geom.contype, geom.conaffinity = CONTACT_WORLD


def _add_body(spec, body: SceneBody, free: bool, assets: dict[str, bytes]) -> None:
    """One furniture body: origin on the floor under its bounds' centre, one mesh geom per hull."""
    hulls = [trimesh.convex.convex_hull(h) for h in map(_as_points, body.hulls) if _volume(h) > _MIN_HULL_VOLUME]
    if not hulls:
        raise InputError(f"{body.name} has no convex hull with volume: it cannot collide")
    lo = np.min([h.bounds[0] for h in hulls], axis=0)
    hi = np.max([h.bounds[1] for h in hulls], axis=0)
    origin = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, max(lo[2], 0.0)])
    mb = spec.worldbody.add_body(name=body.name, pos=origin)
    contact = CONTACT_WORLD
    density = 0.0
    if free:
        mb.add_freejoint(name=f"{body.name}_free")
        contact = CONTACT_DYNAMIC
        volume = float(sum(h.volume for h in hulls))
        mass = body.mass if body.mass is not None else furniture_mass(body.kind, volume)
        density = mass / volume  # hulls may overlap a little: the body's total mass is ``mass``
    for k, hull in enumerate(hulls):
        name = f"{body.name}_hull_{k}"
        local = trimesh.Trimesh(hull.vertices - origin, hull.faces, process=False)
        assets[f"{name}.stl"] = trimesh.exchange.stl.export_stl(local)
        spec.add_mesh(name=name, file=f"{name}.stl")
        geom = mb.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name,
                           rgba=[0.62, 0.45, 0.3, 1.0] if body.seating else [0.5, 0.5, 0.55, 1.0])
        geom.contype, geom.conaffinity = contact
        if free:
            geom.density = density


def _as_points(hull: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(hull, dtype=np.float64).reshape(-1, 3))


def _volume(points: np.ndarray) -> float:
    """Convex hull volume of points, m^3 (0 for flat or too few points)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        return float(ConvexHull(points).volume) if len(points) >= 4 else 0.0
    except QhullError:
        return 0.0
