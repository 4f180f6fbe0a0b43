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
re-rendered with a :class:`CacheWarning`. Temporaries left by killed writers are removed by
whoever next takes a key's lock or writes an entry; a live writer's never are (see
:mod:`scenes.atomic`).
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

#: Bump when the file layout, the metadata or an integrator's estimator changes.
CACHE_FORMAT_VERSION = 3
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
            "component": settings.component, "spp": settings.spp, "seed": settings.seed,
            "passes": settings.passes, "footprint": settings.footprint,
            "method_params": dict(sorted(settings.params.items())),
            "variant_family": variant_family(variant), "mitsuba_version": mi.__version__}


def cache_key(fields: dict) -> str:
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


class Cache:
    def __init__(self, root: str | Path | None = None):
        base = Path(root).expanduser() if root is not None else default_cache_dir()
        self.dir = base / "references"
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
            fd, probe = tempfile.mkstemp(prefix=".probe-", dir=self.dir)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            raise InputError(f"cache directory {base} is not writable ({reason}); set "
                             f"{ENV_VAR} or pass a writable directory") from None

    def entry(self, key: str) -> Path:
        return self.dir / f"{key}.exr"

    @contextmanager
    def locked(self, key: str):
        from filelock import FileLock

        with FileLock(str(self.dir / f"{key}.lock")):
            # Also on a hit, which writes nothing: a killed writer's temporary of this key would
            # otherwise stay until the key is rendered again.
            atomic.remove_stale(self.dir)
            yield
