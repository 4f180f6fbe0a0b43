"""Loading a scene once, by Mitsuba, and translating it for the rasterizer."""
from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

from .errors import SceneError, is_interrupt
from .mitsuba_variant import mitsuba
from .model import SceneData
from .source import (SceneSource, check_file, check_parameters, check_sample_counts,
                     content_hash, resolve)
from .translate import translate

MAX_RESOLUTION = 16384  # larger than any GL implementation's framebuffer limit


class MitsubaWarning(UserWarning):
    """A warning Mitsuba logged (routed through :mod:`warnings`: one ``ssgi: warning:`` line
    in the CLI, never raw text on stdout, where it would corrupt ``--json``)."""


_APPENDER = []  # the one appender this process installed (kept alive here)


def quiet_drjit() -> None:
    """Dr.Jit's own warnings are about its kernel cache in the user's home folder (one that
    cannot be written, a full disk), not about the scene, and it prints them straight to
    stderr: silenced, before its first use (they are printed when its backends start)."""
    import drjit as dr

    if dr.log_level() != dr.LogLevel.Error:
        dr.set_log_level(dr.LogLevel.Error)


#: What Mitsuba logs when SIGINT reaches it during a render.
INTERRUPT_LOG = "Received interrupt signal"


def route_native_logs(mi) -> None:
    """Once per process: Mitsuba's log messages become :class:`MitsubaWarning` warnings
    (Warn and above; it raises its errors itself)."""
    if _APPENDER:
        return

    class _ToWarnings(mi.Appender):
        def append(self, level, text):
            # Ctrl-C: the command says "interrupted" itself (and a worker's would print a
            # warning with its source line beside it)
            if level >= mi.LogLevel.Warn and INTERRUPT_LOG not in text:
                warnings.warn(_mitsuba_message(text), MitsubaWarning, stacklevel=2)

        def log_progress(self, *args, **kwargs):
            pass

    appender = _ToWarnings()
    logger = mi.logger()
    logger.clear_appenders()
    logger.add_appender(appender)
    _APPENDER.append(appender)


@dataclass
class LoadedScene:
    """A scene as Mitsuba loaded it and as the rasterizer sees it (:attr:`data`).

    Every Mitsuba scene alive in a process slows every render of every other: Dr.Jit traces a
    virtual call (a BSDF's ``eval``, an emitter's ``sample``) for each registered instance of
    the class, of every scene (Mitsuba issue 1700, the maintainers' advice: keep alive only
    what renders). Measured on cornell's direct reference (llvm_ad_rgb, 2 cores):
    0.60 s with cornell alone, 1.79 s with the other 19 built-in scenes loaded; its 64 spp
    area reference 0.18 s against 1.35 s. So a caller that holds many scenes (``ssgi report``)
    calls :meth:`release_mitsuba` on those it is not rendering; :attr:`mitsuba` loads the
    file again when it is next needed, and refuses a file that changed in between."""

    source: SceneSource
    data: SceneData
    parameters: dict[str, str]
    resolution: tuple[int, int]
    _mitsuba: object = field(default=None, repr=False, compare=False)  # mi.Scene, or None
    #: the film size :func:`load` asked Mitsuba for (None: the file's own), asked again on reload
    _film: tuple[int, int] | None = field(default=None, repr=False, compare=False)
    #: a copy of the sensor's sampler, kept when the scene is released: a sampler takes no
    #: part in Dr.Jit's virtual calls, and :meth:`sample_count` then loads nothing
    _sampler: object = field(default=None, repr=False, compare=False)

    @property
    def name(self) -> str:
        return self.source.name

    @property
    def content_hash(self) -> str:
        return self.data.content_hash

    @property
    def mitsuba(self):
        """The mi.Scene (loaded again after :meth:`release_mitsuba`)."""
        if self._mitsuba is None:
            scene, actual = _load_mitsuba(self.source, self.parameters, self._film)
            if content_hash(self.source.path, self.parameters, actual) != self.content_hash:
                raise SceneError(f"{self.source.path}: the scene or a file it references changed "
                                 "while it was in use; run the command again")
            self._mitsuba = scene
        return self._mitsuba

    def sample_count(self, n: int) -> int:
        """The samples per pixel the scene's own sampler renders when asked for ``n``: at least
        ``n``, rounded up to what its pattern takes (``multijitter``: a whole grid, so 32 gives
        35, 5 x 7; ``ldsampler``, ``stratified``: a square; ``independent``: ``n``)."""
        if self._sampler is None:
            self._sampler = self.mitsuba.sensors()[0].sampler().clone()
        probe = self._sampler.clone()
        with warnings.catch_warnings():  # the rounding is stated by the caller, not logged
            warnings.simplefilter("ignore", MitsubaWarning)
            probe.set_sample_count(int(n))
        return int(probe.sample_count())

    def release_mitsuba(self) -> None:
        """Drop the mi.Scene (see the class docstring); :attr:`data` stays."""
        self._mitsuba = None


def split_resolution(text: str) -> tuple[int, int]:
    """``N`` or ``WxH`` -> (width, height) as written, any whole numbers."""
    m = re.fullmatch(r"\s*(-?\d+)\s*(?:[xX]\s*(-?\d+)\s*)?", str(text))
    if not m:
        raise SceneError(f"resolution must be N or WxH with whole numbers; got {text!r}")
    w = int(m.group(1))
    return w, int(m.group(2)) if m.group(2) is not None else w


def parse_resolution(text: str) -> tuple[int, int]:
    """``N`` or ``WxH`` -> (width, height), each in 1..MAX_RESOLUTION."""
    w, h = split_resolution(text)
    check_resolution((w, h))
    return w, h


def check_resolution(res: tuple[int, int]) -> None:
    w, h = res
    if not (1 <= w <= MAX_RESOLUTION and 1 <= h <= MAX_RESOLUTION):
        raise SceneError(f"resolution must be between 1 and {MAX_RESOLUTION} per side; "
                         f"got {w}x{h}")


def _mitsuba_message(exc) -> str:
    # Mitsuba's messages carry a "[file.cpp:123]" prefix and may span several lines.
    text = " ".join(str(exc).split())
    return re.sub(r"\[[\w./]+:\d+\]\s*", "", text)


def _load_mitsuba(source: SceneSource, params: dict, resolution) -> tuple[object, tuple]:
    """(mi.Scene, its film size) of the file, the film set to ``resolution`` when given."""
    check_sample_counts(source.path, params)  # on every load, a reload of a changed file too
    quiet_drjit()
    mi = mitsuba()
    route_native_logs(mi)
    try:
        # No merging (shapes keep their ids) and serial parsing (a stable shape order).
        scene = mi.load_file(str(source.path), parallel=False, optimize=False, **params)
    except MemoryError:
        raise
    except Exception as exc:  # noqa: BLE001 - Mitsuba reports every parse/plugin error this way
        if is_interrupt(exc):  # Ctrl-C while Mitsuba parsed: not a broken scene file
            raise KeyboardInterrupt from exc
        raise SceneError(f"{source.path}: Mitsuba cannot load the scene: "
                         f"{_mitsuba_message(exc)}") from None
    sensors = scene.sensors()
    if len(sensors) != 1:
        raise SceneError(f"{source.path}: exactly one sensor is needed; got {len(sensors)}")
    if resolution is not None:
        film = mi.traverse(sensors[0])
        film["film.size"] = list(resolution)
        film.update()
    actual = tuple(int(v) for v in sensors[0].film().size())
    if resolution is None:  # the file's own film: the same limits as --res
        try:
            check_resolution(actual)
        except SceneError as exc:
            raise SceneError(f"{source.path}: plugin 'hdrfilm', parameter 'width/height': "
                             f"{exc}") from None
    return scene, actual


def load(spec: str | Path | SceneSource, *, resolution: tuple[int, int] | None = None,
         parameters: dict | None = None) -> LoadedScene:
    """Load a built-in name or XML path with Mitsuba and translate it to :class:`SceneData`.

    ``resolution`` overrides the film size (the horizontal field of view is kept; built-in
    scenes default to their registry resolution);
    ``parameters`` override the file's ``<default>`` values.
    """
    source = spec if isinstance(spec, SceneSource) else resolve(spec)
    check_file(source)
    params = check_parameters(source.path, parameters or {})
    if resolution is None and source.info is not None:
        resolution = source.info.resolution  # the library's film, whatever the XML says
    if resolution is not None:
        check_resolution(resolution)
    scene, actual = _load_mitsuba(source, params, resolution)
    digest = content_hash(source.path, params, actual)
    data = translate(scene, source.path, params, content_hash=digest)
    if source.info is not None:  # what the renderer may know of a library scene, by value
        data = replace(data, info=source.info.to_dict())
    return LoadedScene(source=source, data=data, parameters=params, resolution=actual,
                       _mitsuba=scene, _film=resolution,
                       _sampler=scene.sensors()[0].sampler().clone())


def one_scene_at_a_time(step, jobs: list, scene_of):
    """``step`` for jobs grouped by scene: first every scene's Mitsuba objects are released,
    and each scene's are released again after its last job (a job loads them when it needs
    them), so a render never runs beside the other scenes' (see :class:`LoadedScene`)."""
    last = {}
    for job in jobs:
        scene_of(job).release_mitsuba()
        last[id(scene_of(job))] = job

    def run(job):
        try:
            return step(job)
        finally:
            if last[id(scene_of(job))] is job:
                scene_of(job).release_mitsuba()
    return run


class SceneShelf:
    """Loaded scenes kept for reuse by key, the ``maxsize`` asked for last (None: all); only
    the one asked for last keeps its Mitsuba objects, the others load theirs again on use
    (:class:`LoadedScene`: every live Mitsuba scene slows every other's renders)."""

    def __init__(self, maxsize: int | None = None):
        self.maxsize = maxsize
        self._scenes: dict = {}  # key -> LoadedScene, the newest last

    def get(self, key, load) -> LoadedScene:
        """The scene kept under ``key``, else ``load()``'s, kept."""
        ld = self._scenes.pop(key, None)
        if ld is None:
            ld = load()
        for other in self._scenes.values():
            other.release_mitsuba()
        self._scenes[key] = ld
        while self.maxsize is not None and len(self._scenes) > self.maxsize:
            del self._scenes[next(iter(self._scenes))]
        return ld

    def clear(self) -> None:
        self._scenes.clear()


def load_data(spec, **kwargs) -> SceneData:
    return load(spec, **kwargs).data


__all__ = ["LoadedScene", "SceneShelf", "load", "load_data", "one_scene_at_a_time", "parse_resolution", "check_resolution",
           "MitsubaWarning"]
