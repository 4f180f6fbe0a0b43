"""Shared fixtures of the robustness tests: one reference cache per session (never the user's),
scene files written into a session folder, and a check that a folder holds no partial files.

Everything here is real: Mitsuba renders at small sizes, the EGL renderer, the ``ssgi`` CLI in
subprocesses (``tests.helpers.run_ssgi``).
"""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

#: Reference samples per pixel for the hard cases: enough for a noise floor, cheap at 64x64.
SPP = 16


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory) -> Path:
    """The session's reference cache, also exported as SSGI_CACHE_DIR for in-process calls."""
    path = tmp_path_factory.mktemp("robustness-cache")
    old = os.environ.get("SSGI_CACHE_DIR")
    os.environ["SSGI_CACHE_DIR"] = str(path)
    yield path
    if old is None:
        os.environ.pop("SSGI_CACHE_DIR", None)
    else:
        os.environ["SSGI_CACHE_DIR"] = old


def complete(path: Path) -> bool:
    """Whether an EXR/PNG reads to its last pixel, or a JSON file parses (other kinds: True)."""
    import OpenImageIO as oiio

    path = Path(path)
    if path.suffix in (".exr", ".png"):
        inp = oiio.ImageInput.open(str(path))
        if inp is None:
            oiio.geterror()  # consume it: OpenImageIO would prepend it to the next error
            return False
        ok = inp.read_image() is not None
        inp.close()
        return ok
    if path.suffix == ".json":
        try:
            json.loads(path.read_text())
        except (ValueError, RecursionError):  # a deeply nested input is not complete JSON either
            return False
    return True


def partial_files(*folders: Path, ignore: tuple = ()) -> list[str]:
    """Temporaries (``.tmp``, ``.probe-``, ``.write-probe``) and unreadable EXR/PNG/JSON files
    under ``folders``: what a crashed or refused command must never leave behind."""
    bad = []
    for folder in folders:
        if not Path(folder).exists():
            continue
        for f in sorted(Path(folder).rglob("*")):
            if f.is_dir():
                continue
            name = f.name
            if name in ignore:
                continue
            if ".tmp" in name or name.startswith((".probe-", ".write-probe")):
                bad.append(f"{f} (temporary)")
            elif not complete(f):
                bad.append(f"{f} (incomplete {f.suffix[1:].upper()})")
    return bad


def valid_cache_entries(cache: Path) -> dict[str, dict]:
    """key -> header of every entry in the cache, each read completely and matching its key
    (temporaries, dot-files that pathlib's ``*`` matches, are not entries)."""
    from groundtruth import exr
    from groundtruth.reference import META_FIELDS

    out = {}
    for f in sorted((Path(cache) / "references").glob("[!.]*.exr")):
        if not f.is_file():
            continue  # a folder someone made at an entry's name: no entry (and never removed)
        means, _, meta = exr.read(f, META_FIELDS)
        assert meta["key"] == f.stem, f
        assert all(a.size for a in means.values()), f
        out[f.stem] = meta
    return out
