"""The runnable demos in examples/: each imports and parses its arguments (fast); the chair-mesh demo
runs whole on a procedural armchair (slow)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_help(script: Path) -> None:
    out = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "usage" in out.stdout, out.stderr


def test_there_are_the_three_populate_demos() -> None:
    names = {p.name for p in EXAMPLES}
    assert {"populate_default_room.py", "populate_sofa_bench_room.py", "sit_on_chair_mesh.py"} <= names


@pytest.mark.slow
def test_sit_on_chair_mesh_runs(tmp_path) -> None:
    script = next(p for p in EXAMPLES if p.name == "sit_on_chair_mesh.py")
    out = subprocess.run([sys.executable, str(script), "--out", str(tmp_path), "--no-video"], capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "run" / "report.json").is_file() and "seat 0" in out.stdout
