"""Expanded shader texts are reused (renderer/glsl.py ``_expanded``) only while every file they
were made from holds the same bytes: ``ssgi compare --watch`` re-renders on a save, and a text
kept from before it would re-render the old shader."""
from __future__ import annotations

import os

import pytest

from renderer import glsl
from renderer.errors import RendererError

FRAG = '#include "helper.glsl"\nvoid main() { }\n'


def _write_keeping_stat(path, text: str) -> None:
    """Rewrite ``path`` with text of the same length and put its timestamps back: a save within
    the file system's timestamp tick, which a cache keyed by size and mtime would miss."""
    st = path.stat()
    assert len(text.encode()) == st.st_size
    path.write_text(text)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))


def test_an_include_edited_within_one_timestamp_tick_is_read_again(tmp_path):
    helper = tmp_path / "helper.glsl"
    helper.write_text("float helper() { return 1.0; }\n")
    (tmp_path / "pass.frag").write_text(FRAG)
    first = glsl.source(tmp_path / "pass.frag")
    assert "return 1.0;" in first
    assert glsl.source(tmp_path / "pass.frag") == first  # reused: nothing changed
    _write_keeping_stat(helper, "float helper() { return 2.0; }\n")
    second = glsl.source(tmp_path / "pass.frag")
    assert "return 2.0;" in second and "return 1.0;" not in second


def test_a_file_made_beside_the_shader_replaces_the_built_in_include_at_once(tmp_path):
    """Quoted includes look in the including file's folder first: a kept text that had found
    the built-in file must not outlive a file of that name made beside the shader."""
    (tmp_path / "pass.frag").write_text('#include "common/random.glsl"\nvoid main() { }\n')
    built_in = glsl.source(tmp_path / "pass.frag")
    assert (glsl.ROOT / "common" / "random.glsl").read_text().splitlines()[0] in built_in
    (tmp_path / "common").mkdir()
    (tmp_path / "common" / "random.glsl").write_text("float users_own_random() { return 0.5; }\n")
    assert "users_own_random" in glsl.source(tmp_path / "pass.frag")


def test_a_reused_text_records_the_files_a_fresh_one_does(tmp_path):
    (tmp_path / "helper.glsl").write_text("float helper() { return 1.0; }\n")
    (tmp_path / "pass.frag").write_text(FRAG)
    with glsl.recording() as fresh:
        glsl.source(tmp_path / "pass.frag")
    with glsl.recording() as reused:
        glsl.source(tmp_path / "pass.frag")
    assert reused == fresh == {(tmp_path / "pass.frag").resolve(),
                               (tmp_path / "helper.glsl").resolve()}


def test_a_removed_include_fails_as_it_would_on_a_first_read(tmp_path):
    (tmp_path / "helper.glsl").write_text("float helper() { return 1.0; }\n")
    (tmp_path / "pass.frag").write_text(FRAG)
    glsl.source(tmp_path / "pass.frag")
    (tmp_path / "helper.glsl").unlink()
    with pytest.raises(RendererError, match=r'#include "helper.glsl" names no file'):
        glsl.source(tmp_path / "pass.frag")


def test_an_unchanged_text_is_reused_not_expanded_again(tmp_path):
    (tmp_path / "helper.glsl").write_text("float helper() { return 1.0; }\n")
    (tmp_path / "pass.frag").write_text(FRAG)
    assert glsl._expanded(tmp_path / "pass.frag") is glsl._expanded(tmp_path / "pass.frag")


def test_an_include_link_pointed_at_another_file_is_read_again(tmp_path):
    (tmp_path / "v1.glsl").write_text("float helper() { return 1.0; }\n")
    (tmp_path / "v2.glsl").write_text("float helper() { return 2.0; }\n")
    (tmp_path / "helper.glsl").symlink_to("v1.glsl")
    (tmp_path / "pass.frag").write_text(FRAG)
    assert "return 1.0;" in glsl.source(tmp_path / "pass.frag")
    (tmp_path / "helper.glsl").unlink()
    (tmp_path / "helper.glsl").symlink_to("v2.glsl")
    with glsl.recording() as files:
        assert "return 2.0;" in glsl.source(tmp_path / "pass.frag")
    assert (tmp_path / "v2.glsl").resolve() in files
    assert (tmp_path / "v1.glsl").resolve() not in files


def test_a_shader_reached_through_a_link_includes_from_the_links_folder(tmp_path):
    """Includes are looked up beside the path that named the shader, as a fresh expansion
    does: a text kept by the file's resolved path had given b's shader a's helper."""
    for folder, value in (("a", "1.0"), ("b", "2.0")):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "helper.glsl").write_text(f"float helper() {{ return {value}; }}\n")
    (tmp_path / "a" / "pass.frag").write_text(FRAG)
    (tmp_path / "b" / "pass.frag").symlink_to("../a/pass.frag")
    assert "return 1.0;" in glsl.source(tmp_path / "a" / "pass.frag")
    assert "return 2.0;" in glsl.source(tmp_path / "b" / "pass.frag")


def test_a_relative_path_is_the_current_folders(tmp_path, monkeypatch):
    for folder, value in (("a", "1.0"), ("b", "2.0")):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "helper.glsl").write_text(f"float helper() {{ return {value}; }}\n")
        (tmp_path / folder / "pass.frag").write_text(FRAG)
    monkeypatch.chdir(tmp_path / "a")
    assert "return 1.0;" in glsl.source(glsl.Path("pass.frag"))
    monkeypatch.chdir(tmp_path / "b")
    assert "return 2.0;" in glsl.source(glsl.Path("pass.frag"))


def test_an_include_read_before_by_another_name_must_still_be_there(tmp_path):
    """A file included twice is read once; the second name's folder going away fails a fresh
    expansion, so it fails a kept one too."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "helper.glsl").write_text("float helper() { return 1.0; }\n")
    (tmp_path / "pass.frag").write_text('#include "helper.glsl"\n#include "sub/../helper.glsl"\n'
                                        "void main() { }\n")
    glsl.source(tmp_path / "pass.frag")
    (tmp_path / "sub").rmdir()
    with pytest.raises(RendererError, match=r'#include "sub/../helper.glsl" names no file'):
        glsl.source(tmp_path / "pass.frag")
