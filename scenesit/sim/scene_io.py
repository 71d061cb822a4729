"""Scene folders: write a built scene (``DIR/scene.xml``, ``DIR/meshes/``, ``DIR/seats.json``,
``DIR/manifest.json``) whole or not at all, and load one back as an editable MjSpec."""
from __future__ import annotations

import json
import os
from pathlib import Path

import mujoco

from scenesit.atomic import atomic_dir
from scenesit.errors import InputError
from scenesit.schema import SeatsDocument

SCENE_XML = "scene.xml"
MESH_DIR = "meshes"
SEATS_JSON = "seats.json"
MANIFEST_JSON = "manifest.json"


def write_scene(spec: mujoco.MjSpec, out_dir: str | os.PathLike, seats: SeatsDocument, manifest: dict) -> Path:
    """Write a scene folder atomically; an existing folder is replaced only once complete.

    The written ``scene.xml`` is loaded back with ``mujoco.MjModel.from_xml_path`` before
    the folder is moved into place, so what lands there loads in plain MuJoCo.

    Args:
        spec: a spec from ``build_scene_spec`` (mesh files in ``spec.assets``).
        out_dir: the scene folder.
        seats: the seats document (``seats.json``).
        manifest: JSON-ready build record (``manifest.json``).

    Returns:
        The scene folder.

    Raises:
        InputError: ``out_dir`` is an existing file, or the scene does not load.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir} is an existing file, not a folder")
    spec.compile()  # fail before anything is written
    with atomic_dir(out_dir) as tmp:
        meshes = tmp / MESH_DIR
        meshes.mkdir()
        for name, data in spec.assets.items():
            (meshes / name).write_bytes(data)
        (tmp / SCENE_XML).write_text(spec.to_xml())
        seats.save(tmp / SEATS_JSON)
        (tmp / MANIFEST_JSON).write_text(json.dumps(manifest, indent=1) + "\n")
        try:
            mujoco.MjModel.from_xml_path(str(tmp / SCENE_XML))
        except ValueError as exc:
            raise InputError(f"the written scene does not load in MuJoCo: {exc}") from exc
    return out_dir


def load_scene(scene_dir: str | os.PathLike) -> tuple[mujoco.MjSpec, SeatsDocument]:
    """Load a scene folder as an MjSpec (to add humanoids to and compile) and its seats.

    The spec's ``meshdir`` is made absolute, so it compiles wherever the caller works and
    whatever it is attached to.

    Args:
        scene_dir: a folder written by ``write_scene`` (``scenesit build-scene``).

    Returns:
        (spec, seats).

    Raises:
        InputError: the folder, its scene.xml or its seats.json is missing or unreadable.
    """
    scene_dir = Path(scene_dir)
    xml = scene_dir / SCENE_XML
    if not xml.is_file():
        raise InputError(f"{scene_dir} is not a scene folder (no {SCENE_XML}): build one with "
                         f"`scenesit build-scene SCAN --out {scene_dir}`")
    try:
        spec = mujoco.MjSpec.from_file(str(xml))
    except ValueError as exc:
        raise InputError(f"{xml} does not load in MuJoCo: {exc}") from exc
    spec.meshdir = str((scene_dir / MESH_DIR).resolve())
    return spec, SeatsDocument.load(scene_dir / SEATS_JSON)
