"""``ssgi compare ... --watch``: re-render and re-compare whenever a file the comparison depends
on changes: the method's GLSL (its passes' folders and ``renderer/common``), a user method's
spec and shader, the scene file and the files it references.

The loop polls modification times (no extra dependency, the same on every file system); a
change is taken when it has settled for one poll, so an editor's save-as-rename is one change.
Each run is a full :func:`reports.compare.compare` at the comparison's settings, with one timed
render and HDR-FLIP without its Monte Carlo floor (the floor costs seconds; ``ssgi compare``
without ``--watch`` has it). A run that fails on bad input (a shader that does not compile, a
broken spec) prints its one line and the loop waits for the next change.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from scenes.errors import InputError

POLL_SECONDS = 0.1
GLSL_SUFFIXES = (".glsl", ".frag", ".vert", ".comp")


def watched_files(loaded, method: str) -> list[Path]:
    """Every file whose change can change the comparison."""
    from renderer import glsl, registry

    ms = registry.get(method)
    files: set[Path] = set()
    folders = {glsl.ROOT / "common"}
    if ms.origin == "built-in":
        import importlib

        for p in ms.passes:
            module = importlib.import_module(p.build.__module__)
            folders.add(Path(module.__file__).parent)
        folders.add(glsl.ROOT / "direct")
        folders.add(glsl.ROOT / "gbuffer")
        folders.add(glsl.ROOT / "shadows")
    elif ms.spec_path is not None:
        spec = Path(ms.spec_path)
        files.add(spec)
        folders.add(spec.parent)
    for folder in folders:
        files.update(f for f in folder.iterdir() if f.suffix in GLSL_SUFFIXES or
                     f.name.endswith(".toml"))
    from scenes.outputs import scene_inputs

    files.add(Path(loaded.source.path))
    files.update(Path(f) for f in scene_inputs(loaded.source.path))  # meshes, textures
    return sorted(files)


def _snapshot(files: list[Path]) -> dict[Path, tuple]:
    out = {}
    for f in files:
        try:
            st = f.stat()
            out[f] = (st.st_mtime_ns, st.st_size)
        except OSError:
            out[f] = None
    return out


def watch(run: Callable[[], str], files: Callable[[], list[Path]], emit: Callable[[str], None],
          *, runs: int | None = None, poll: float = POLL_SECONDS) -> int:
    """Call ``run`` (which returns the text to show) now and after every settled change of
    ``files()``; stop after ``runs`` runs (None: until interrupted). Returns the runs made."""
    done = 0
    watched: list[Path] = []
    seen: dict = {}

    def once() -> None:
        nonlocal done, watched, seen
        # The files as this run reads them: a save from here on, while it renders or just
        # after it prints, is a change the loop sees (a snapshot taken after the run would
        # absorb it, and that edit would never be compared).
        watched = files()
        seen = _snapshot(watched)
        t0 = time.perf_counter()
        try:
            text = run()
        except InputError as exc:
            text = f"ssgi: error: {' '.join(str(exc).split())}"
        later = files()  # a spec or scene may now name other files: watch those from now
        seen = {f: seen[f] if f in seen else _snapshot([f])[f] for f in later}
        watched = later
        emit(f"{text}\n  ({time.perf_counter() - t0:.2f} s; watching {len(watched)} files)")
        done += 1

    once()
    while runs is None or done < runs:
        time.sleep(poll)
        now = _snapshot(watched)
        if now == seen:
            continue
        while True:  # settled: unchanged for one more poll
            time.sleep(poll)
            later = _snapshot(watched)
            if later == now:
                break
            now = later
        once()
    return done
