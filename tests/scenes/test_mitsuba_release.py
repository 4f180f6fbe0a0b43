"""A scene's Mitsuba objects are dropped and loaded again (scenes.loader.LoadedScene): every
live Mitsuba scene slows every other's renders, so the report and the sweep keep one at a time.
"""
from __future__ import annotations

import shutil

import pytest

import scenes
from reports import report
from scenes.errors import SceneError

RES = (24, 16)


def test_reloaded_scene_is_the_same_scene():
    ld = scenes.load("cornell", resolution=RES)
    first = ld.mitsuba
    shapes = sorted(s.id() for s in first.shapes())
    ld.release_mitsuba()
    assert ld._mitsuba is None
    again = ld.mitsuba
    assert again is not first
    assert sorted(s.id() for s in again.shapes()) == shapes
    assert tuple(int(v) for v in again.sensors()[0].film().size()) == RES
    assert ld.mitsuba is again  # loaded once, then kept


def test_a_file_at_its_own_film_reloads_at_it(tmp_path):
    src = scenes.resolve("cornell").path
    path = tmp_path / src.name
    shutil.copy(src, path)
    ld = scenes.load(path)  # not a library name: the XML's own film
    ld.release_mitsuba()
    assert tuple(int(v) for v in ld.mitsuba.sensors()[0].film().size()) == ld.resolution


def test_reload_refuses_a_file_changed_in_between(tmp_path):
    src = scenes.resolve("cornell").path
    path = tmp_path / src.name
    shutil.copy(src, path)
    ld = scenes.load(path, resolution=RES)
    ld.release_mitsuba()
    path.write_text(path.read_text() + "\n<!-- edited -->\n")
    with pytest.raises(SceneError, match="changed while it was in use"):
        ld.mitsuba


def test_one_scene_at_a_time_keeps_only_the_working_scene():
    a, b = (scenes.load(n, resolution=RES) for n in ("cornell", "ao-corner"))
    jobs = [(a, 1), (a, 2), (b, 1)]
    seen = []

    def step(job):
        job[0].mitsuba  # what a reference render does
        seen.append([ld.name for ld in (a, b) if ld._mitsuba is not None])
        return job[1]

    assert scenes.one_scene_at_a_time(step, jobs, lambda j: j[0])(jobs[0]) == 1
    assert seen == [["cornell"]]  # b was released before anything ran
    run = scenes.one_scene_at_a_time(step, jobs, lambda j: j[0])
    seen.clear()
    assert [run(j) for j in jobs] == [1, 2, 1]
    assert seen == [["cornell"], ["cornell"], ["ao-corner"]]
    assert a._mitsuba is None and b._mitsuba is None


def test_shelf_keeps_the_scenes_and_one_live_mitsuba_scene():
    shelf = scenes.SceneShelf(maxsize=2)
    loads = []

    def loader(name):
        def load():
            loads.append(name)
            return scenes.load(name, resolution=RES)
        return load

    a = shelf.get("a", loader("cornell"))
    b = shelf.get("b", loader("ao-corner"))
    assert a._mitsuba is None and b._mitsuba is not None
    assert shelf.get("a", loader("cornell")) is a  # kept: not loaded again
    assert a._mitsuba is None and b._mitsuba is None  # b released; a loads on use
    a.mitsuba
    shelf.get("c", loader("furnace"))  # over maxsize: the oldest (b) leaves the shelf
    assert a._mitsuba is None
    assert shelf.get("b", loader("ao-corner")) is not b
    assert loads == ["cornell", "ao-corner", "furnace", "ao-corner"]


def _watch_renders(monkeypatch, label):
    """[(label of the scene rendered, labels of the scenes with live Mitsuba objects)] as each
    real Mitsuba render ends, over every scene loaded from now on."""
    from groundtruth import render as gt_render

    loaded, seen = [], []
    real_load, real_render = scenes.load, gt_render.render

    def load(*args, **kwargs):
        ld = real_load(*args, **kwargs)
        loaded.append(ld)
        return ld

    def render(ld, settings, **kwargs):
        out = real_render(ld, settings, **kwargs)
        seen.append((label(ld), [label(x) for x in loaded if x._mitsuba is not None]))
        return out

    monkeypatch.setattr(scenes, "load", load)
    monkeypatch.setattr(gt_render, "render", render)
    return loaded, seen


def test_report_renders_each_reference_beside_no_other_scene(tmp_path, monkeypatch):
    """Through the report with an empty cache: as each Mitsuba render ends, the one scene
    with live Mitsuba objects is the scene it rendered."""
    loaded, seen = _watch_renders(monkeypatch, lambda ld: ld.name)
    rep = report.build(["cornell", "ao-corner"], tmp_path / "out", resolution=(16, 16), spp=8,
                       cache_dir=tmp_path / "cache", repeats=1, methods=["direct"])
    assert [c["scene"] for c in rep["comparisons"]] == ["cornell", "ao-corner"]
    assert [name for name, _ in seen] == ["cornell"] * 2 + ["ao-corner"] * 2
    assert all(live == [name] for name, live in seen), seen
    assert all(ld._mitsuba is None for ld in loaded)


def test_sweep_times_mitsuba_beside_no_other_scene(tmp_path, monkeypatch):
    """A sweep over a scene parameter loads a scene per value; the equal-error fit's timed
    Mitsuba renders run with only their own scene live."""
    from reports import sweep

    _, seen = _watch_renders(monkeypatch, lambda ld: ld.parameters["d"])
    monkeypatch.setenv("SSGI_CACHE_DIR", str(tmp_path / "cache"))
    r = sweep.run("far-wall", "ssao", {"d": ["0.1", "0.5"]}, resolution=(16, 16), spp=8,
                  repeats=1, spps=(2, 4))
    assert len(r["points"]) == 2
    assert {d for d, _ in seen} == {"0.1", "0.5"}
    assert all(live == [d] for d, live in seen), seen
