"""Shared fixtures of the affordance tests: synth rooms, their scans, world-frame scans."""
from __future__ import annotations

import functools

import numpy as np
import pytest
import trimesh

from scenesit.reconstruct import WorldScan
from scenesit.synth import generate_room, scan_room


def world_scan(points: np.ndarray, *, faces: np.ndarray | None = None) -> WorldScan:
    """A WorldScan of world-frame points (or a mesh), identity input frame."""
    return WorldScan(points=np.asarray(points, dtype=np.float64), colors=None, normals=None,
                     faces=None if faces is None else np.asarray(faces, dtype=np.int64),
                     input_to_world=np.eye(4), up_input=np.array([0.0, 0.0, 1.0]), scale=1.0,
                     floor_inlier_fraction=0.0)


def floor_mesh(center_xy=(0.0, 0.0), size=(4.0, 4.0)) -> trimesh.Trimesh:
    """A thin floor slab (top at z = 0) of ``size`` metres centred at ``center_xy``."""
    slab = trimesh.creation.box(extents=(size[0], size[1], 0.02))
    slab.apply_translation((center_xy[0], center_xy[1], -0.01))
    return slab


@functools.lru_cache(maxsize=None)
def synth_room_scan(seed: int, n_points: int = 200_000):
    """(room, scan) of a synth room, scanned with ``default_rng([seed, 1])``; cached per session."""
    room = generate_room(seed)
    return room, scan_room(room, np.random.default_rng([seed, 1]), n_points=n_points)


@pytest.fixture
def rng() -> np.random.Generator:
    """A fixed random source per test."""
    return np.random.default_rng(12345)


@pytest.fixture
def make_world():
    """``make_world(points, faces=None) -> WorldScan`` (see ``world_scan``)."""
    return world_scan


@pytest.fixture
def make_floor():
    """``make_floor(center_xy, size) -> trimesh.Trimesh`` (see ``floor_mesh``)."""
    return floor_mesh


@pytest.fixture
def synth_room():
    """``synth_room(seed, n_points) -> (Room, ScanPoints)``, cached (see ``synth_room_scan``)."""
    return synth_room_scan
