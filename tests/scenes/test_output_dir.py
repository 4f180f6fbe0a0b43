"""scenes.outputs.check_output_dir: the try leaves the file system as it found it, the user's own
folders included, and refuses what no writer could write into."""
from __future__ import annotations

import os

import pytest

from scenes.errors import InputError
from scenes.outputs import check_output_dir


def _tree(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_missing_folders_are_made_for_the_try_and_removed(tmp_path):
    check_output_dir(tmp_path / "a" / "b" / "c")
    assert _tree(tmp_path) == []


def test_a_path_through_a_missing_folder_keeps_the_users_empty_folder(tmp_path, monkeypatch):
    """new/../empty: as typed, new/.. and empty looked missing while new was, and the clean-up
    removed the user's empty folder (and left new behind)."""
    (tmp_path / "empty").mkdir()
    monkeypatch.chdir(tmp_path)
    check_output_dir(tmp_path / "new" / ".." / "empty")
    check_output_dir(os.path.join("new", "..", "empty"))
    assert _tree(tmp_path) == ["empty"]


def test_a_dangling_link_is_refused_and_left_alone(tmp_path):
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "nowhere" / "target")
    # mkdir's own reason had been "File exists", of a path that does not
    with pytest.raises(InputError, match="is a link to .*nowhere.*, which does not exist"):
        check_output_dir(link)
    assert link.is_symlink() and not (tmp_path / "nowhere").exists()


def test_a_link_to_a_folder_is_a_folder(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    check_output_dir(tmp_path / "link" / "sub")
    assert _tree(tmp_path) == ["link", "real"]
