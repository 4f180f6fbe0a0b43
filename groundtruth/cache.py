"""The content-addressed reference cache.

Location: an explicit ``cache_dir`` argument, else ``$SSGI_CACHE_DIR``, else
``platformdirs.user_cache_dir("ssgi-validate")``; entries live in its ``references/`` folder as
``<key>.exr``. The key is the SHA-256 of a canonical JSON object holding the cache format
version, the scene's content hash (XML, referenced files, parameters, resolution), the
component, total spp, seed, passes, the pixel footprint (``centre`` or ``area``), the
component's own parameters (radius, max_depth, depth tolerance: only those that change its
image), the Mitsuba version and the *variant family*:
``jit`` for ``llvm_ad_rgb``/``cuda_ad_rgb`` (the same sampler streams and the same estimator:
their images agree up to floating-point rounding) or ``scalar`` for ``scalar_rgb``, which draws
a different noise realisation for the same seed. The exact variant is in the metadata.

Entries written before the footprint existed (all of them ``area``) have keys without it, so
no request addresses them any more: they are re-rendered on demand, never read as either
footprint; and a file at a current key whose header lacks the field fails the field-by-field
check like any other mismatch.

One ``filelock.FileLock`` per key (``<key>.lock``) serialises the processes asking for the same
reference: the first renders, the others wait and then read the entry. An entry is used only
if it reads completely and its header matches the key field by field; otherwise it is
re-rendered with a :class:`CacheWarning`; an entry or lock name that is a directory is bad
input, never deleted. Temporaries left by killed writers are removed by whoever next takes a
key's lock or writes an entry; a live writer's never are (see :mod:`scenes.atomic`). A cache
folder that cannot be written is still read (see :class:`Cache`).
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from scenes import atomic
from scenes.errors import InputError

from . import integrators

#: Bump when the file layout, the metadata or an integrator's estimator changes (4: the centre
#: rays spread over groundtruth.footprint.CENTRE_SQUARE).
CACHE_FORMAT_VERSION = 4
ENV_VAR = "SSGI_CACHE_DIR"


class CacheWarning(UserWarning):
    """A cache entry was unusable (truncated, corrupt or stale) and is re-rendered."""


def variant_family(variant: str) -> str:
    return "scalar" if variant.startswith("scalar") else "jit"


def default_cache_dir() -> Path:
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("ssgi-validate"))


def key_fields(scene_hash: str, settings, variant: str) -> dict:
    import mitsuba as mi

    return {"cache_format": CACHE_FORMAT_VERSION, "scene_hash": scene_hash,
            "component": settings.component,
            "integrator_version": integrators.VERSIONS[settings.component],
            "spp": settings.spp, "seed": settings.seed,
            "passes": settings.passes, "footprint": settings.footprint,
            "method_params": dict(sorted(settings.params.items())),
            "variant_family": variant_family(variant), "mitsuba_version": mi.__version__}


def cache_key(fields: dict) -> str:
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


class Cache:
    """The cache folder. One that exists but cannot be written (a read-only mount, a shared
    folder of someone else's) still serves its valid entries: ``writable`` is False, entries
    are read without a lock (each is renamed into place whole, so a reader never sees part of
    one) and a miss is bad input, said before any render."""

    def __init__(self, root: str | Path | None = None):
        base = Path(root).expanduser() if root is not None else default_cache_dir()
        self.base = base
        self.dir = base / "references"
        self.writable, self.reason = True, None
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cache directory {base} is not writable "
                             f"({exc.strerror or type(exc).__name__}); set {ENV_VAR} or pass "
                             "a writable directory") from None
        try:
            fd, probe = tempfile.mkstemp(prefix=".probe-", dir=self.dir)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            self.writable, self.reason = False, exc.strerror or type(exc).__name__
            if not os.access(self.dir, os.R_OK | os.X_OK):
                raise InputError(f"cache directory {base} is neither writable nor readable "
                                 f"({self.reason}); set {ENV_VAR} or pass a writable "
                                 "directory") from None

    def entry(self, key: str) -> Path:
        return self.dir / f"{key}.exr"

    def require_writable(self, what: str) -> None:
        """A render into this cache is about to start: refuse a read-only one first."""
        if not self.writable:
            raise InputError(f"cache directory {self.base} is not writable ({self.reason}) and "
                             f"holds no valid entry for {what}; set {ENV_VAR} or pass a "
                             "writable directory")

    def check_entry(self, key: str) -> None:
        """The entry and lock names of ``key`` are regular files or absent: anything else (a
        directory someone made there) is never replaced or deleted by the suite."""
        for path in (self.entry(key), self.dir / f"{key}.lock"):
            if (path.exists() or path.is_symlink()) and not path.is_file():
                raise InputError(f"cache entry {path} is not a regular file (a directory or a "
                                 "dangling link, not made by ssgi): remove it, or set "
                                 f"{ENV_VAR} to another folder")

    @contextmanager
    def locked(self, key: str):
        from filelock import FileLock

        self.check_entry(key)
        if not self.writable:  # no lock file can be made; readers need none
            yield
            return
        with FileLock(str(self.dir / f"{key}.lock")):
            # Also on a hit, which writes nothing: a killed writer's temporary of this key would
            # otherwise stay until the key is rendered again.
            atomic.remove_stale(self.dir)
            yield
