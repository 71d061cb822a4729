"""Bundled rooms in scenes/: small, well-formed, and still what their README's command makes."""
import re
from pathlib import Path

import numpy as np
import pytest

from scenesit.schema import SeatsDocument
from scenesit.synth import generate_room

SCENES = Path(__file__).resolve().parents[2] / "scenes"
NAMES = ("default", "lounge", "office")


def _seed(name: str) -> int:
    text = (SCENES / name / "README.md").read_text()
    match = re.search(rf"scenesit make-room --seed (\d+) --out scenes/{name}\b", text)
    assert match, f"scenes/{name}/README.md should say how it was made"
    return int(match.group(1))


@pytest.mark.parametrize("name", NAMES)
def test_bundled_scene_files(name):
    folder = SCENES / name
    assert sum(f.stat().st_size for f in folder.iterdir()) < 5 * 2**20
    head = (folder / "scan.ply").read_bytes()[:400].decode("ascii", "replace")
    assert "format binary_little_endian 1.0" in head and "property uchar red" in head
    n = int(re.search(r"element vertex (\d+)", head).group(1))
    assert 100_000 <= n <= 2_000_000
    truth = SeatsDocument.load(folder / "truth.json")
    assert truth.input == "scan.ply" and sum(o.points for o in truth.objects) > 0
    assert (folder / "room.ply").stat().st_size > 1000


@pytest.mark.parametrize("name", NAMES)
def test_bundled_truth_matches_its_seed(name):
    """Regenerating the README's seed gives the same seats and objects (the generator has not drifted)."""
    bundled = SeatsDocument.load(SCENES / name / "truth.json")
    fresh = generate_room(_seed(name)).truth("scan.ply")
    assert len(bundled.seats) == len(fresh.seats) and len(bundled.objects) == len(fresh.objects)
    for a, b in zip(bundled.seats, fresh.seats):
        assert (a.kind, a.object_id, a.has_backrest) == (b.kind, b.object_id, b.has_backrest)
        np.testing.assert_allclose(a.center, b.center, atol=1e-4)
        np.testing.assert_allclose(a.forward, b.forward, atol=1e-4)
    for a, b in zip(bundled.objects, fresh.objects):
        assert a.kind == b.kind
        np.testing.assert_allclose(a.bbox_min, b.bbox_min, atol=1e-4)


def test_default_room_has_mixed_seats():
    truth = SeatsDocument.load(SCENES / "default" / "truth.json")
    kinds = {s.kind for s in truth.seats}
    assert 3 <= len(truth.seats) <= 5 and {"chair", "sofa", "stool"} <= kinds
    assert any(s.has_backrest and s.kind == "chair" for s in truth.seats)
