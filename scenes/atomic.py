"""Atomic file writes, the temporaries killed writers leave, and test-only fault points.

Every file the suite produces (cache entries, renders, report pages and images, textures) is
written to a temporary sibling ``.tmp-<stem>-<pid>-<token><suffix>`` and moved over its final
name with ``os.replace``: a reader sees the earlier file or the new one, never part of one.

Stale temporaries. A writer holds an exclusive ``flock`` on its temporary from creation until
the rename. The kernel drops that lock when the process dies, SIGKILL included, so a temporary
whose lock can be taken belongs to a dead writer. :func:`remove_stale` deletes exactly those,
and every process runs it on a folder before its first write there, so rerunning a killed
command leaves no temporary behind (once per folder: a report writes hundreds of images into
one, and listing it again for each of them cost 0.9 s of a warm report). A live writer's
temporary is never deleted, whatever its pid says (pids are reused and mean nothing across
hosts or containers sharing a folder); on a filesystem without locks nothing is deleted.

Fault points (tests only: nothing else may set these variables)::

    SSGI_FAULT_PAUSE=<stage>[:<glob>]   SSGI_FAULT_MARKER=<path>

stop the process in the first atomic write whose final file name matches ``<glob>``
(``fnmatch``, default ``*``) at ``<stage>``:

``mid-write``
    part of the temporary's bytes are on disk (its size is checked), the rest not yet written;
``before-rename``
    the temporary is complete and closed, ``os.replace`` not yet called.

There the process writes ``<path>`` (JSON: stage, final, temp, pid), says so on stderr and
waits until ``<path>`` is deleted, then goes on; a test kills it exactly there or lets it
finish; one left waiting (its test died) gives up after ``PAUSE_LIMIT_S`` with an error.
The variables are read only at the points themselves, so unset they cost one dictionary
lookup per point.

Every file is checked before its rename: :func:`write_bytes` compares the temporary's size
and bytes with what it meant to write, :func:`write_image` reads the image back to its last
pixel and compares it with the pixels given. A write that does not complete (a full disk, the
file size limit of ``ulimit -f``, a library that reports success for a truncated file) raises
:class:`WriteError` naming the file and, where it can tell, why; the final name is left as it
was and no temporary stays behind.
"""
from __future__ import annotations

import errno
import fcntl
import fnmatch
import json
import os
import re
import resource
import secrets
import sys
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

from .errors import interrupted

PAUSE_VAR = "SSGI_FAULT_PAUSE"
MARKER_VAR = "SSGI_FAULT_MARKER"
STAGES = ("mid-write", "before-rename")
PAUSE_LIMIT_S = 600.0

#: Image rows per write call: OpenEXR's ZIP block height, so splitting adds no buffering and
#: a file of more than one block has a point where part of it is on disk.
ROWS_PER_PART = 16

_TEMP = re.compile(r"\.tmp-.+-\d+-[0-9a-f]{8}(\.[^.]+)?")
_paused = False  # one pause per process: a resumed writer runs to the end
_pause_lock = threading.Lock()
#: A temporary keeps this much of the final stem (and a suffix up to MAX_SUFFIX characters), so
#: that any final name the file system takes has a temporary it takes too.
TEMP_STEM, MAX_SUFFIX = 64, 16


#: errno values that mean the machine, not the input, ran out of something (exit code 3 at the
#: command boundaries: ssgi.common, and the `python -m reports.*` tools that write files).
RESOURCE_ERRNOS = frozenset({errno.ENOSPC, errno.EFBIG, errno.EDQUOT, errno.ENOMEM})


class WriteError(OSError):
    """A file could not be written completely (``errno`` says why where it is known:
    ``ENOSPC``, ``EFBIG``, ``EIO``); ``filename`` is the final name."""


def temp_name(final: Path) -> Path:
    """A fresh temporary sibling of ``final``: a dot-file with the final suffix (the image
    writers pick the format from it) that no lookup of a final name can mistake for it."""
    suffix = final.suffix if len(final.suffix) <= MAX_SUFFIX else ""
    return final.with_name(f".tmp-{final.stem[:TEMP_STEM]}-{os.getpid()}-"
                           f"{secrets.token_hex(4)}{suffix}")


def is_temporary(name: str) -> bool:
    """Whether ``name`` is one of :func:`temp_name`'s (nothing else is ever removed)."""
    return name.startswith(".tmp-") and _TEMP.fullmatch(name) is not None


def remove_stale(folder: str | Path) -> list[Path]:
    """Delete the temporaries in ``folder`` that no live process holds; returns them."""
    try:
        entries = [e for e in os.scandir(folder) if is_temporary(e.name)]
    except (FileNotFoundError, NotADirectoryError):
        return []
    removed = []
    for entry in entries:
        path = Path(entry.path)
        try:
            fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC)
        except OSError:
            continue  # renamed into place meanwhile, or not a plain file: not ours to judge
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                continue  # held by its writer, or a filesystem without locks: cannot tell
            if _names(fd, path):  # not renamed between listing and locking
                path.unlink()
                removed.append(path)
        except OSError:
            pass  # best effort: gone meanwhile, or someone else's (sticky folder); never fatal
        finally:
            os.close(fd)
    return removed


def write_bytes(final: str | Path, data: bytes,
                check: Callable[[Path], None] | None = None) -> Path:
    """Write ``data`` to ``final`` atomically. The temporary's size and bytes are compared
    with ``data``, then ``check(temp)`` runs on it, before the rename; an exception there
    leaves ``final`` as it was and no temporary."""
    final = Path(final)
    with _temporary(final) as (tmp, fd):
        half = len(data) // 2
        _write_all(fd, data[:half])
        mid_write(final, tmp)
        _write_all(fd, data[half:])
        size = os.fstat(fd).st_size
        if size != len(data) or os.pread(fd, len(data) + 1, 0) != data:
            raise _incomplete(final, tmp, f"{size} of {len(data)} bytes read back")
        if check is not None:
            check(tmp)
    return final


def write_text(final: str | Path, text: str) -> Path:
    return write_bytes(final, text.encode("utf-8"))


def write_image(final: str | Path, spec, pixels, *, error: type[Exception] = OSError,
                check: Callable[[Path], None] | None = None) -> Path:
    """Write ``pixels`` ((H, W, C), matching the OpenImageIO ``spec``) to ``final`` atomically,
    ``ROWS_PER_PART`` rows per call, and read it back before the rename (then ``check(temp)``
    runs, as in :func:`write_bytes`). A spec the pixels do not match or a file the library
    refuses raises ``error`` naming ``final``; a write that does not complete (read back short
    or different) raises :class:`WriteError`."""
    import numpy as np
    import OpenImageIO as oiio

    final = Path(final)
    pixels = np.ascontiguousarray(pixels)
    if pixels.shape[:2] != (spec.height, spec.width):
        raise error(f"cannot write {final}: pixels must be {spec.height}x{spec.width} to match "
                    f"the image spec; got {pixels.shape[0]}x{pixels.shape[1]}")
    with _temporary(final) as (tmp, _):
        out = oiio.ImageOutput.create(str(tmp))
        if out is None or not out.open(str(tmp), spec):
            message = " ".join(oiio.geterror().split())
            _raise_if_incomplete(final, tmp, message)
            raise error(f"cannot write {final}: {message}")
        ok = True
        try:
            for y in range(0, spec.height, ROWS_PER_PART):
                if y:
                    mid_write(final, tmp)
                ok = out.write_scanlines(y, min(y + ROWS_PER_PART, spec.height), 0,
                                         pixels[y:y + ROWS_PER_PART])
                if not ok:
                    break
        finally:
            ok = out.close() and ok
        if not ok:
            message = " ".join((out.geterror() or oiio.geterror()).split())
            _raise_if_incomplete(final, tmp, message)
            raise error(f"cannot write {final}: {message}")
        _read_back(final, tmp, spec, pixels)
        if check is not None:
            check(tmp)
    return final


def _read_back(final: Path, tmp: Path, spec, pixels) -> None:
    """The temporary, read to its last pixel, holds ``pixels`` (as the spec stores them)."""
    import numpy as np
    import OpenImageIO as oiio

    if tmp.suffix.lower() == ".png":
        # Before libpng reads it: on a truncated file libpng prints its own line to stderr
        # ("libpng error: IDAT: Read error"), beside the one the command gives.
        problem = _png_problem(tmp)
        if problem is not None:
            raise _incomplete(final, tmp, problem)
    inp = oiio.ImageInput.open(str(tmp))
    if inp is None:
        raise _incomplete(final, tmp, f"it cannot be opened ({' '.join(oiio.geterror().split())})")
    try:
        have = inp.spec()
        names = tuple(have.channelnames)
        got = inp.read_image(0, 0, 0, have.nchannels, spec.format)
        problem = None if got is not None else " ".join(inp.geterror().split()) or "short"
    finally:
        inp.close()
    if problem is not None:
        raise _incomplete(final, tmp, f"its pixels cannot be read back ({problem})")
    if (have.width, have.height) != (spec.width, spec.height) or \
            sorted(names) != sorted(spec.channelnames):
        raise _incomplete(final, tmp, f"it reads back as {have.width}x{have.height} with "
                                      f"channels {', '.join(names)}")
    kind = str(spec.format)
    want = {"float": np.float32, "half": np.float16, "uint8": np.uint8,
            "uint16": np.uint16}.get(kind)
    got = np.asarray(got).reshape(spec.height, spec.width, have.nchannels)
    # OpenEXR stores channels sorted by name: put them back in the order they were given
    got = got[..., [names.index(n) for n in spec.channelnames]]
    if want is not None:
        expect = pixels.reshape(got.shape).astype(want, copy=False)
        if not np.array_equal(got, expect, equal_nan=np.issubdtype(want, np.floating)):
            raise _incomplete(final, tmp, "the pixels read back differ from those written")


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _png_problem(path: Path) -> str | None:
    """What keeps ``path`` from being a whole PNG (its chunks, each whole with a matching CRC,
    up to IEND and nothing after it), or None."""
    import zlib

    data = path.read_bytes()
    if not data.startswith(PNG_SIGNATURE):
        return f"its {len(data)} bytes do not start with the PNG signature"
    at = len(PNG_SIGNATURE)
    while at + 12 <= len(data):
        length = int.from_bytes(data[at:at + 4], "big")
        end = at + 12 + length
        if end > len(data):
            break
        kind, crc = data[at + 4:at + 8], data[end - 4:end]
        if zlib.crc32(data[at + 4:end - 4]).to_bytes(4, "big") != crc:
            return f"its {kind.decode('latin-1')!r} chunk at byte {at} fails its CRC"
        if kind == b"IEND":
            return None if end == len(data) else f"{len(data) - end} bytes follow its end"
        at = end
    return f"it ends after {len(data)} bytes, before its IEND chunk"


def _why(tmp: Path) -> tuple[int, str]:
    """(errno, words) for a file that came out short: the file size limit, a full disk."""
    try:
        size = os.stat(tmp).st_size
    except OSError:
        size = None
    soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
    if soft != resource.RLIM_INFINITY and size is not None and size >= soft:
        return errno.EFBIG, f"the file size limit (ulimit -f) of {soft} bytes was reached"
    try:
        st = os.statvfs(tmp.parent)
        if st.f_bavail * st.f_frsize < (1 << 20):
            return errno.ENOSPC, "no space left on the device"
    except OSError:
        pass
    return errno.EIO, "the written file is incomplete"


def _incomplete(final: Path, tmp: Path, what: str) -> WriteError:
    code, why = _why(tmp)
    return WriteError(code, f"cannot write {final}: {why} ({what})", str(final))


def _raise_if_incomplete(final: Path, tmp: Path, message: str) -> None:
    """A library's failure that is really the disk or the size limit is a WriteError."""
    code, why = _why(tmp)
    if code != errno.EIO:
        raise WriteError(code, f"cannot write {final}: {why} ({message or 'write failed'})",
                         str(final))


def mid_write(final: Path, tmp: Path) -> None:
    """Fault point between two parts of a file (see the module docstring)."""
    spec = os.environ.get(PAUSE_VAR)
    if spec:
        _pause(spec, "mid-write", final, tmp)


_swept: set[str] = set()  # the folders this process has run remove_stale on
_sweep_lock = threading.Lock()  # a report writes its images from several threads


def _sweep_once(folder: Path) -> None:
    key = os.path.abspath(folder)
    with _sweep_lock:
        if key not in _swept:
            remove_stale(folder)
            _swept.add(key)


@contextmanager
def _temporary(final: Path):
    _sweep_once(final.parent)
    try:
        tmp, fd = _create(final)
    except OSError as exc:
        raise _as_write_error(final, exc) from None
    try:
        yield tmp, fd
        _hold(fd)  # again: where flock is emulated by POSIX locks (NFS), closing any fd drops it
        spec = os.environ.get(PAUSE_VAR)
        if spec:
            _pause(spec, "before-rename", final, tmp)
        os.replace(tmp, final)
    except OSError as exc:  # a failed write or rename: no temporary left, one clear error
        tmp.unlink(missing_ok=True)
        if isinstance(exc, WriteError):
            raise
        raise _as_write_error(final, exc) from None
    except BaseException:  # a failed check, a signal: no temporary left behind
        tmp.unlink(missing_ok=True)
        raise
    finally:
        os.close(fd)  # the lock goes with it, after the rename


def _as_write_error(final: Path, exc: OSError) -> WriteError:
    words = exc.strerror or " ".join(str(exc).split()) or type(exc).__name__
    if exc.errno == errno.EISDIR or (exc.errno in (errno.EEXIST, errno.ENOTEMPTY)
                                     and final.is_dir()):
        words = "it is a directory"
    elif exc.errno == errno.EFBIG:
        soft, _ = resource.getrlimit(resource.RLIMIT_FSIZE)
        if soft != resource.RLIM_INFINITY:
            words = f"the file size limit (ulimit -f) of {soft} bytes was reached ({words})"
    elif exc.errno in (errno.ENOSPC, errno.EDQUOT):
        words = f"no space left on the device ({words})"
    return WriteError(exc.errno, f"cannot write {final}: {words}", str(final))


def _create(final: Path) -> tuple[Path, int]:
    for _ in range(100):
        tmp = temp_name(final)
        try:
            fd = os.open(tmp, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
        except FileExistsError:
            continue
        _hold(fd)
        # Between creating and locking, a cleaner may have taken the unlocked file for a dead
        # writer's and deleted it: then start again under a new name.
        if _names(fd, tmp):
            return tmp, fd
        os.close(fd)
    raise OSError(f"cannot create a temporary beside {final}: 100 names were taken")


def _hold(fd: int) -> None:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
    except OSError:
        pass  # no locks on this filesystem: no cleaner can take one either, so none deletes it


def _names(fd: int, path: Path) -> bool:
    """Whether ``path`` is still the file open as ``fd``."""
    try:
        st = os.stat(path, follow_symlinks=False)
    except FileNotFoundError:
        return False
    own = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (own.st_dev, own.st_ino)


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _pause(spec: str, stage: str, final: Path, tmp: Path) -> None:
    global _paused
    want, _, pattern = spec.partition(":")
    if want not in STAGES:
        raise RuntimeError(f"{PAUSE_VAR} must be <stage>[:<glob>] with stage one of "
                           f"{', '.join(STAGES)}; got {spec!r}")
    if _paused or want != stage or not fnmatch.fnmatchcase(final.name, pattern or "*"):
        return
    if stage == "mid-write" and os.stat(tmp).st_size == 0:
        return  # the writer's buffer holds everything so far: pause at a later part
    marker = os.environ.get(MARKER_VAR)
    if not marker:
        raise RuntimeError(f"{PAUSE_VAR}={spec!r} needs {MARKER_VAR}, the file to create when "
                           f"paused; it is unset")
    with _pause_lock:  # writers on several threads: one of them pauses, once
        if _paused:
            return
        _paused = True
    part = f"{marker}.part"
    with open(part, "w") as f:
        json.dump({"stage": stage, "final": str(final), "temp": str(tmp), "pid": os.getpid()}, f)
    os.replace(part, marker)  # the test reads the marker whole or not at all
    print(f"ssgi: paused at {stage} of {final} (pid {os.getpid()}); delete {marker} to go on",
          file=sys.stderr, flush=True)
    end = time.monotonic() + PAUSE_LIMIT_S
    while os.path.exists(marker):
        if interrupted():  # paused on a report's evaluation thread, which SIGINT never reaches
            raise KeyboardInterrupt
        if time.monotonic() > end:
            raise RuntimeError(f"{PAUSE_VAR}: {marker} was neither deleted nor this process "
                               f"killed within {PAUSE_LIMIT_S:.0f} s; giving up the write")
        time.sleep(0.01)
