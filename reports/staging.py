"""A report's images go to a folder of their own and replace ``images/`` only at the end.

Comparisons write their PNGs as they finish. Written into ``images/`` itself, a report that was
interrupted or failed left the last run's folder half replaced: its pages (and its
``report.json``, still the old run's) beside images of another resolution or scene. So the new
images go to ``.tmp-images-PID-HEX`` beside it, removed on any error, and :func:`swap_in`
renames it into place once every comparison is done and the pages are made, so that only
the writes of the pages and of ``report.json`` (last, each atomic) follow it. A folder left
by a process that was killed (its PID gone) is removed by the next run.
"""
from __future__ import annotations

import os
import re
import secrets
import shutil
from contextlib import contextmanager
from pathlib import Path

from scenes import interrupts

PREFIX = ".tmp-images-"
_NAME = re.compile(re.escape(PREFIX) + r"(?:old-)?(\d+)-[0-9a-f]{8}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's, alive
        return True
    return True


def remove_stale(out: Path) -> list[Path]:
    """Remove the staging folders in ``out`` whose process is gone; returns them."""
    removed = []
    try:
        entries = list(os.scandir(out))
    except (FileNotFoundError, NotADirectoryError):
        return removed
    for e in entries:
        m = _NAME.fullmatch(e.name)
        if m and e.is_dir(follow_symlinks=False) and not _alive(int(m.group(1))):
            shutil.rmtree(e.path, ignore_errors=True)
            removed.append(Path(e.path))
    return removed


def _name(out: Path, old: bool = False) -> Path:
    return out / f"{PREFIX}{'old-' if old else ''}{os.getpid()}-{secrets.token_hex(4)}"


@contextmanager
def staged(folder: Path):
    """A fresh staging folder beside ``folder`` for the block; removed if the block raises."""
    with staged_in(folder.parent, final=folder) as stage:
        yield stage


def write_together(out: Path, write):
    """``write(stage)`` into a fresh staging folder in ``out``, then each file it made renamed
    into ``out``; returns what ``write`` returned. A write that fails or is interrupted leaves
    ``out`` as it was, not with some of a comparison's images new and the rest old or absent
    (``ssgi compare`` under a file size limit had kept the reference and method PNGs); only
    the renames, one per file, come after the last write."""
    with staged_in(out) as stage:
        made = write(stage)
        with interrupts.held():  # a Ctrl-C between two renames would leave a mixed set
            for name in sorted(os.listdir(stage)):
                os.replace(stage / name, out / name)
    return made


@contextmanager
def staged_in(out: Path, final: Path | None = None):
    """A fresh staging folder in ``out`` for the block; removed after it, whatever happens. A
    write into it that could not complete names the file where it was going (in ``final``,
    default ``out``), not the staging folder the user never sees."""
    out.mkdir(parents=True, exist_ok=True)
    remove_stale(out)
    stage = _name(out)
    stage.mkdir()
    try:
        yield stage
    except OSError as exc:
        shutil.rmtree(stage, ignore_errors=True)
        where, there = f"{stage}{os.sep}", f"{final or out}{os.sep}"
        for field in ("strerror", "filename"):
            value = getattr(exc, field)
            if isinstance(value, str):
                setattr(exc, field, value.replace(where, there))
        raise
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    shutil.rmtree(stage, ignore_errors=True)  # swapped in already, or unused


def swap_in(stage: Path, folder: Path) -> None:
    """``stage`` becomes ``folder``; the folder it replaces is removed."""
    old = None
    with interrupts.held():  # a Ctrl-C between the two renames would leave no folder at all
        if folder.is_symlink() or folder.exists():
            old = _name(folder.parent, old=True)
            os.replace(folder, old)
        os.replace(stage, folder)
    if old is not None:
        if old.is_symlink():
            old.unlink()
        else:
            shutil.rmtree(old, ignore_errors=True)
