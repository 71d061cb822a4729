"""Outputs are written whole or not at all."""
import pytest

from scenesit.atomic import atomic_dir, atomic_path, write_text
from scenesit.errors import InputError


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.ply"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            assert tmp.suffix == ".ply" and tmp.parent == tmp_path
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_atomic_path_replaces_on_success(tmp_path):
    target = tmp_path / "a.txt"
    write_text(target, "one")
    write_text(target, "two")
    assert target.read_text() == "two"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_atomic_dir_keeps_old_contents_until_success(tmp_path):
    out = tmp_path / "run"
    with atomic_dir(out) as tmp:
        (tmp / "x").write_text("1")
    with pytest.raises(ValueError):
        with atomic_dir(out) as tmp:
            (tmp / "y").write_text("2")
            raise ValueError
    assert sorted(p.name for p in out.iterdir()) == ["x"]
    with atomic_dir(out) as tmp:
        (tmp / "z").write_text("3")
    assert sorted(p.name for p in out.iterdir()) == ["z"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_outputs_get_ordinary_permissions(tmp_path):
    write_text(tmp_path / "f.txt", "x")
    with atomic_dir(tmp_path / "d") as tmp:
        (tmp / "g").write_text("y")
    assert (tmp_path / "f.txt").stat().st_mode & 0o044 == 0o044
    assert (tmp_path / "d").stat().st_mode & 0o055 == 0o055


def test_a_file_in_the_way_is_a_clear_error(tmp_path):
    (tmp_path / "blocker").write_text("")
    with pytest.raises(InputError, match="is a file"):
        with atomic_path(tmp_path / "blocker" / "out.ply"):
            pass
    with pytest.raises(InputError, match="is a file"):
        with atomic_dir(tmp_path / "blocker"):
            pass
