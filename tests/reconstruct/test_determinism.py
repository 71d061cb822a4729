"""Deterministic results: the same file gives byte-identical seats JSON whatever the thread count."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from scenesit.reconstruct import load_scan, to_world
from scenesit.reconstruct.gravity import ransac_plane

ROOM = Path(__file__).resolve().parents[2] / "scenes" / "default" / "scan.ply"
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _detect_json(threads: int) -> bytes:
    env = dict(os.environ, **{k: str(threads) for k in _THREAD_VARS})
    res = subprocess.run([sys.executable, "-m", "scenesit.cli", "detect-seats", str(ROOM), "--json"],
                         capture_output=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr.decode()
    return res.stdout


def test_detect_seats_json_is_byte_identical_at_1_and_2_threads():
    one, two = _detect_json(1), _detect_json(2)
    assert b'"seats"' in one
    assert one == two


def test_ransac_plane_depends_only_on_points_and_seed():
    rng = np.random.default_rng(5)
    pts = np.vstack([np.c_[rng.uniform(0, 4, (3000, 2)), rng.normal(0, 0.003, 3000)],
                     rng.uniform(0, 4, (1000, 3))])
    runs = [ransac_plane(pts, 0.01, np.random.default_rng(7)) for _ in range(3)]
    for model, idx in runs[1:]:
        assert np.array_equal(model, runs[0][0]) and np.array_equal(idx, runs[0][1])
    assert abs(runs[0][0][2]) > 0.99 and len(runs[0][1]) > 2900


def test_to_world_is_repeatable():
    scan = load_scan(ROOM)
    a, b = to_world(scan), to_world(scan)
    assert np.array_equal(a.input_to_world, b.input_to_world)
