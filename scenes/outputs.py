"""Output paths a command will write, checked before any work: of the right kind (a file
where a file is written, a folder where a folder is), short enough for the file system, and
never one of the command's inputs (writing it would replace what the command reads).

Every check raises :class:`scenes.errors.InputError` (exit code 2) naming the option, the
path and the rule.
"""
from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError

#: The longest file name most file systems take (temporaries shorten theirs: scenes.atomic).
NAME_MAX = 255
#: The longest name an image of a comparison gets: ``<scene>.<method>.<this>.png``.
LONGEST_IMAGE_KIND = "blame_offscreen"


def check_output_dir(out: Path) -> None:
    """A folder the command writes into: a directory it can write (tried by writing a file).
    The folders made for the try are removed again: a command refused after this check (a
    bad scene, a bad --method) leaves nothing behind; the writers make them when they write."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"output directory {out} is not a directory")
    if out.is_symlink() and not out.exists():  # mkdir's own word for it is 'File exists'
        raise InputError(f"output directory {out} is a link to {os.readlink(out)}, which does "
                         "not exist")
    if any(len(os.fsencode(part)) > NAME_MAX for part in out.parts):
        raise InputError(f"output directory {out}: a name in the path is longer than "
                         f"{NAME_MAX} bytes")
    # The folders the try makes, named by where they are: as typed, new/../empty counts
    # new/.. and empty as missing while new is, and removing those removed the user's empty.
    # The try itself goes by the path as typed (a dangling link is not a folder).
    missing = [p for p in (out, *out.parents) if not p.exists()]  # deepest first
    made = [p for p in dict.fromkeys(Path(os.path.realpath(m)) for m in missing)
            if not os.path.lexists(p)]
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-probe-{os.getpid()}"  # per process: runs may share a folder
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"output directory {out} is not writable "
                         f"({exc.strerror or type(exc).__name__})") from None
    finally:
        for p in made:
            try:
                p.rmdir()  # only while empty: another run may have written into it meanwhile
            except OSError:
                break


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_not_input(outputs, inputs, what: str = "output") -> None:
    """No output path may be (or be a link to) one of the ``inputs``."""
    ins = [Path(p) for p in inputs if p is not None]
    for out in outputs:
        out = Path(out)
        for inp in ins:
            if _same(out, inp) or out.resolve() == inp.resolve():
                raise InputError(f"{what} {out} is also an input of this command ({inp}); "
                                 "writing it would replace that input: choose another path")


def check_name_length(path: Path, what: str) -> None:
    size = len(os.fsencode(Path(path).name))
    if size > NAME_MAX:
        raise InputError(f"{what} {path}: the file name is {size} bytes; at most {NAME_MAX} "
                         "are allowed")


def check_output_file(path: Path, what: str, *, inputs=()) -> Path:
    """A file the command will write: a name, not a directory, its folder creatable and
    writable, not one of ``inputs``. The folder is created."""
    path = Path(path)
    if str(path) in ("", "."):
        raise InputError(f"{what} needs a file name; got {str(path)!r}")
    check_name_length(path, what)
    if path.is_dir():
        raise InputError(f"{what} {path} is a directory; it must name a file")
    if path.exists() and not path.is_file():
        raise InputError(f"{what} {path} is not a regular file")
    check_not_input([path], inputs, what)
    check_output_dir(path.parent)
    return path


def check_outputs(folder: Path, names, inputs, what: str) -> None:
    """Files ``names`` the command will write into ``folder``: each short enough, not a
    directory, not one of ``inputs``."""
    for name in names:
        path = Path(folder) / name
        check_name_length(path, what)
        if any(len(os.fsencode(part)) > NAME_MAX for part in path.parts):
            raise InputError(f"{what} {folder}: a name in the path is longer than {NAME_MAX} "
                             "bytes")
        if path.is_dir():
            raise InputError(f"{what}: {path} is a directory; the command writes a file there")
    check_not_input([Path(folder) / n for n in names], inputs, what)


def scene_inputs(spec) -> list[Path]:
    """The files a SCENE argument reads (the XML and the files it references); none when it
    does not resolve (the command's own load then says why)."""
    from .source import referenced_files, resolve

    try:
        path = resolve(spec).path
        return [path, *referenced_files(path)]
    except InputError:
        return []
