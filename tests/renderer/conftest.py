"""Fixtures for the renderer tests: one GL context per session (``ctx.error`` checked before
and after every test, like moderngl's own tests), scenes loaded once per size, Mitsuba
references cached in a session folder."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import scenes  # noqa: E402


@pytest.fixture(scope="session")
def ctx():
    from renderer.context import get_context

    return get_context()


@pytest.fixture(autouse=True)
def gl_clean(request):
    if "ctx" not in request.fixturenames:
        yield
        return
    c = request.getfixturevalue("ctx")
    assert c.error == "GL_NO_ERROR"
    yield
    assert c.error == "GL_NO_ERROR"


_SHELF = scenes.SceneShelf()


def load(name: str, res: int):
    """Each scene at each size loaded once; only the one asked for last keeps its Mitsuba
    objects (the references here render in the session: scenes.SceneShelf)."""
    return _SHELF.get((name, res), lambda: scenes.load(name, resolution=(res, res)))


@pytest.fixture(scope="session")
def loaded():
    return load


@pytest.fixture(scope="session")
def gt_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("gt-cache")


DELTA_LIT = [s.name for s in scenes.SCENES if s.name != "furnace"]
ALL_SCENES = [s.name for s in scenes.SCENES]
