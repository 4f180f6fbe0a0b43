"""``ssgi compare ... --watch``: re-render and re-compare whenever a file the comparison depends
on changes: the method's GLSL (its passes' folders and ``renderer/common``), a user method's
spec and shader, the scene file and the files it references.

The loop polls modification times (no extra dependency, the same on every file system); a
change is taken when it has settled for one poll, so an editor's save-as-rename is one change.
Each run is a full :func:`reports.compare.compare` at the comparison's settings, with one timed
render after a warm-up and HDR-FLIP without its Monte Carlo floor (the floor costs seconds;
``ssgi compare`` without ``--watch`` has it). A run that fails (a shader that does not compile,
a broken or deleted spec, an output that is not finite) prints its one line and the loop waits
for the next change; with ``--watch-runs N`` the exit code is the last run's.

Besides the folders it names, the loop watches every GLSL file a run read (its includes in any
folder, the shared tracers, the blur): :func:`renderer.glsl.recording`. A change whose files
hold the same bytes as the run before (a touch, a save without an edit) is named and not run.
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


def _digest(f: Path) -> str | None:
    import hashlib

    try:
        return hashlib.blake2b(f.read_bytes(), digest_size=16).hexdigest()
    except OSError:
        return None


def _names(files) -> str:
    names = sorted(f.name for f in files)
    return ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")


def watch(run: Callable[[], str], files: Callable[[], list[Path]], emit: Callable[[str], None],
          *, runs: int | None = None, poll: float = POLL_SECONDS,
          judge: Callable[[BaseException], tuple[int, str] | None] | None = None,
          emit_error: Callable[[str], None] | None = None) -> int:
    """Call ``run`` (which returns the text to show) now and after every settled change of
    ``files()``; stop after ``runs`` runs (None: until interrupted). Returns the last run's
    exit code: 0, or the code ``judge`` gave the error it raised.

    ``judge(exc)``: (exit code, one line) for an error the loop survives, None for one that
    ends it (raised). Default: :class:`InputError` is bad input (2). ``emit_error`` shows that
    line (default: ``emit``)."""
    judge = judge or _judge_input
    emit_error = emit_error or emit
    done = code = 0
    watched: list[Path] = []
    seen: dict = {}
    digests: dict[Path, str | None] = {}

    def current_files() -> list[Path]:
        try:
            return files()
        except Exception as exc:  # noqa: BLE001 - judged below; a deleted spec keeps its folder
            if judge(exc) is None:
                raise
            return watched  # the run meets the same error and says it; watch what we had

    def once() -> None:
        nonlocal done, code, watched, seen, digests
        # The files as this run reads them: a save from here on, while it renders or just
        # after it prints, is a change the loop sees (a snapshot taken after the run would
        # absorb it, and that edit would never be compared).
        watched = current_files()
        seen = _snapshot(watched)
        digests = {f: _digest(f) for f in watched}
        t0 = time.perf_counter()
        try:
            text, code = run(), 0
        except Exception as exc:  # noqa: BLE001 - judged: survived with one line, or raised
            verdict = judge(exc)
            if verdict is None:
                raise
            code, text = verdict
        later = current_files()  # a spec or scene may now name other files: watch those
        for f in later:
            if f not in seen:
                seen[f] = _snapshot([f])[f]
                digests[f] = _digest(f)
        seen = {f: seen[f] for f in later}
        watched = later
        status = f"  ({time.perf_counter() - t0:.2f} s; watching {len(watched)} files)"
        if code:
            emit_error(text)
            emit(status)
        else:
            emit(f"{text}\n{status}")
        done += 1

    # The first list is not judged: a loop with nothing to watch would wait for ever.
    watched = files()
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
        changed = [f for f in watched if now.get(f) != seen.get(f)]
        edited = [f for f in changed if _digest(f) != digests.get(f)]
        if not edited:  # a touch: the same bytes, the same numbers
            emit(f"  ({_names(changed)}: touched, the same bytes; not run again)")
            seen = now
            continue
        emit(f"  (changed: {_names(edited)})")
        once()
    return code


def _judge_input(exc: BaseException) -> tuple[int, str] | None:
    if isinstance(exc, InputError):
        return 2, f"ssgi: error: {' '.join(str(exc).split())}"
    return None
