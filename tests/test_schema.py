"""The seats JSON and trajectory formats: round trips and their one-line errors."""
import json

import numpy as np
import pytest

from scenesit.errors import InputError
from scenesit.schema import SceneObject, Seat, SeatsDocument, Trajectory


def _seat(**kw):
    base = dict(id=0, object_id=3, kind="chair", center=[1.0, 2.0, 0.45], forward=[0.0, 2.0, 0.1],
                size=[0.45, 0.42], height=0.45, has_backrest=True, confidence=0.9)
    base.update(kw)
    return Seat(**base)


def test_seat_forward_is_normalised_and_horizontal():
    seat = _seat()
    np.testing.assert_allclose(seat.forward, [0.0, 1.0, 0.0])
    assert seat.yaw == pytest.approx(np.pi / 2)


@pytest.mark.parametrize("bad, match", [
    (dict(kind="throne"), "kind"),
    (dict(center=[0.0, np.nan, 0.4]), "center"),
    (dict(forward=[0.0, 0.0, 1.0]), "horizontal"),
    (dict(size=[0.4]), "size"),
])
def test_seat_rejects_bad_fields(bad, match):
    with pytest.raises(InputError, match=match):
        _seat(**bad)


def test_seats_document_round_trip(tmp_path):
    t = np.eye(4)
    t[:3, 3] = [0.5, -1.0, 1.6]
    doc = SeatsDocument(input="room.ply", input_to_world=t, seats=[_seat(), _seat(id=1, kind="sofa")],
                        objects=[SceneObject(id=3, kind="chair", bbox_min=[0, 0, 0], bbox_max=[1, 1, 1], points=99)])
    path = tmp_path / "seats.json"
    doc.save(path)
    back = SeatsDocument.load(path)
    assert back.input == "room.ply" and len(back.seats) == 2 and back.objects[0].points == 99
    np.testing.assert_allclose(back.input_to_world, t)
    np.testing.assert_allclose(back.seats[1].center, doc.seats[1].center)
    raw = json.loads(path.read_text())
    assert set(raw["seats"][0]) >= {"id", "object_id", "kind", "center", "center_input", "forward",
                                     "size", "height", "has_backrest", "confidence"}


def test_seats_document_load_errors(tmp_path):
    with pytest.raises(InputError, match="not found"):
        SeatsDocument.load(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="not a seats JSON"):
        SeatsDocument.load(bad)


def test_trajectory_round_trip_and_model_check(tmp_path):
    traj = Trajectory(qpos=np.arange(12.0).reshape(4, 3), time=np.arange(4) / 30.0, fps=30)
    path = tmp_path / "trajectory.npz"
    traj.save(path)
    back = Trajectory.load(path)
    np.testing.assert_array_equal(back.qpos, traj.qpos)
    assert back.fps == 30
    back.check_model(3)
    with pytest.raises(InputError, match="nq = 5"):
        back.check_model(5)


def test_trajectory_rejects_bad_shapes_and_nan():
    with pytest.raises(InputError, match="qpos"):
        Trajectory(qpos=np.zeros((4, 3)), time=np.zeros(3), fps=30)
    with pytest.raises(InputError, match="NaN"):
        Trajectory(qpos=np.full((2, 3), np.nan), time=np.zeros(2), fps=30)
