"""The method registry: every screen-space method, built in or the user's, declared once.

A **pass** declares its name, its settings, the frame textures it reads and the outputs it
writes, and how it is built and run (:class:`PassDecl`). A **method** declares its passes, the
output that is compared, the ground-truth component and layer it approximates, the layers that
explain its error (visible, screen-bound, blame), its sender model, its cost knob, the scenes it
is benchmarked on and how its terms enter the composite (:class:`Method`). The pipeline's pass
order, ``--method`` choices, which methods a scene calls for, the sweep's timed passes, the
report's knobs and the bench's scenes all come from here.

Built-in methods live one folder each under ``renderer/`` with a ``method.py`` that defines
``METHODS`` (a tuple of :class:`Method`); the folders are found by name, nothing lists them.
User methods are a folder outside the repository (a spec file and GLSL, see
:mod:`renderer.usermethod`) given as ``--method PATH``, or an installed package's entry point in
the ``ssgi.methods`` group; both register under the spec's name for the process.

The frame passes every method shares (``gbuffer``, ``shadows`` when the scene has shadow-casting
lights, ``direct``) run first and ``composite`` last; method passes read only frame textures, so
their order among themselves does not matter and is the folders' order.
"""
from __future__ import annotations

import importlib
import re
from pathlib import Path

from . import usermethod
from .declarations import (FRAME_PASSES, Composite, Knob, Method, PassDecl,  # noqa: F401 - the API
                           PassEnv)
from .errors import RendererError

ROOT = Path(__file__).parent
ENTRY_POINT_GROUP = "ssgi.methods"
#: ``ssgi render --method all``: every built-in method whose ``in_all`` is set and that applies.
ALL = "all"
#: Sender models of the screen-bound layer (what the screen holds for a sender pixel q). The
#: ground truth implements one: q's diffuse direct light toward the camera.
SENDER_MODELS = ("diffuse-direct",)
#: What a scene's materials must offer for a method to apply.
NEEDS = ("diffuse", "glossy", "environment")  # environment: diffuse lit by one
NAME = re.compile(r"^[a-z][a-z0-9-]{0,31}$")


_BUILTIN: dict[str, Method] | None = None
_USER: dict[str, Method] = {}


def _check(m: Method) -> None:
    where = f"method {m.name!r} ({m.origin})"
    if not NAME.match(m.name):
        raise RendererError(f"{where}: a method name is 1-32 of a-z, 0-9 and '-', starting "
                            f"with a letter; got {m.name!r}")
    if m.sender is not None and m.sender not in SENDER_MODELS:
        raise RendererError(f"{where}: sender model must be one of {', '.join(SENDER_MODELS)}; "
                            f"got {m.sender!r}")
    if m.needs is not None and m.needs not in NEEDS:
        raise RendererError(f"{where}: needs must be one of {', '.join(NEEDS)}; got {m.needs!r}")
    outputs = {o for p in m.passes for o in p.outputs}
    if m.output != "direct" and m.output not in outputs:
        raise RendererError(f"{where}: compared output {m.output!r} is not written by its "
                            f"passes ({', '.join(sorted(outputs)) or 'none'})")
    c = m.composite
    if c.environment not in (None, "scale", "replace"):
        raise RendererError(f"{where}: composite environment must be scale, replace or none; "
                            f"got {c.environment!r}")
    for name in (*c.add, *((c.term,) if c.term else ())):
        if name not in outputs:
            raise RendererError(f"{where}: composite term {name!r} is not an output")


def builtin() -> dict[str, Method]:
    """name -> Method for every ``renderer/<folder>/method.py``, in folder order."""
    global _BUILTIN
    if _BUILTIN is None:
        found: dict[str, Method] = {}
        for path in sorted(ROOT.glob("*/method.py")):
            module = importlib.import_module(f"{__package__}.{path.parent.name}.method")
            for m in module.METHODS:
                _check(m)
                if m.name in found or m.name == ALL:
                    raise RendererError(f"method {m.name!r} is declared twice ({path})")
                found[m.name] = m
        _BUILTIN = found
    return _BUILTIN


def names() -> tuple[str, ...]:
    """Every method known now: built-in, then the user's registered in this process."""
    return (*builtin(), *_USER)


#: Names a user method may not take: its pass takes its name, so not the frame's passes'; nor
#: ``scene``, the prefix of a sweep's scene parameters (``--param scene.NAME``).
RESERVED_NAMES = (*FRAME_PASSES, "composite", "scene")


def register(method: Method) -> Method:
    """Add a user method for this process; its name may not shadow a built-in one, nor another
    user method's (the same spec loaded again replaces its earlier version)."""
    _check(method)
    if method.name in builtin() or method.name == ALL:
        raise RendererError(f"user method {method.name!r} ({method.origin}) has the name of a "
                            f"built-in method; rename it in its spec")
    if method.name in RESERVED_NAMES:
        # its pass takes the method's name: the renderer would take it for the frame's own
        # pass (its settings, its timing) and skip it; and `scene.NAME` is a sweep's name for
        # the scene's parameters
        raise RendererError(f"user method {method.name!r} ({method.origin}) has a name the "
                            f"frame's passes or the scene use ({', '.join(RESERVED_NAMES)}); "
                            f"rename it in its spec")
    old = _USER.get(method.name)
    # The same spec loaded again (edited, say) replaces its earlier version.
    if old is not None and old.origin != method.origin and old.spec_path != method.spec_path:
        raise RendererError(f"two user methods are named {method.name!r}: {old.origin} and "
                            f"{method.origin}")
    _USER[method.name] = method
    return method


def _entry_point(name: str) -> Method | None:
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name != name:
            continue
        try:
            target = ep.load()
        except Exception as exc:  # noqa: BLE001 - a user's package failing to import is input
            raise RendererError(f"entry point {ENTRY_POINT_GROUP}:{name} ({ep.value}) cannot be "
                                f"loaded: {type(exc).__name__}: {exc}") from None
        try:
            folder = target() if callable(target) else target
            folder = Path(folder)
        except Exception as exc:  # noqa: BLE001 - the user's package, not ours
            raise RendererError(f"entry point {ENTRY_POINT_GROUP}:{name} ({ep.value}) must give "
                                f"a method folder; it gave {type(exc).__name__}: {exc}") from None
        return register(usermethod.load_spec(folder, builtin(),
                                             origin=f"entry point {ep.value}"))
    return None


def get(name_or_path: str) -> Method:
    """A method by name (built-in, registered or an entry point) or a user folder's path."""
    name = str(name_or_path)
    if name in builtin():
        return builtin()[name]
    if name in _USER:
        return _USER[name]
    if "/" in name or name.endswith(".toml") or (Path(name) / usermethod.SPEC_FILE).is_file():
        return register(usermethod.load_spec(Path(name), builtin()))
    found = _entry_point(name)
    if found is not None:
        return found
    raise RendererError(f"unknown method {name!r} (--method takes {', '.join(names())}, or the "
                        f"path of a user method's folder; `ssgi render` also takes {ALL})")


def loaded(name: str) -> Method | None:
    """The method of this name that is built in or already registered in this process; never
    loads one (a name read from a file is no folder to load)."""
    return builtin().get(name) or _USER.get(name)


def resolve_name(name_or_path: str) -> str:
    """The registered name of ``--method NAME|PATH`` (``all`` stays ``all``)."""
    return ALL if name_or_path == ALL else get(name_or_path).name


def methods_of(name: str, scene) -> list[Method]:
    """The methods one render runs: ``name`` itself, or for ``all`` every built-in method that
    is ``in_all`` and applies to ``scene``. A single method that does not apply is an error."""
    if name == ALL:
        return [m for m in builtin().values() if m.in_all and m.applies_to(scene)]
    m = get(name)
    if not m.applies_to(scene):
        raise RendererError(f"method {m.name!r} needs {m.needs} materials; the scene has none")
    return [m]


def for_scene(scene) -> tuple[str, ...]:
    """The methods a scene calls for: a library scene's declared list (``SceneData.info``),
    else every built-in method whose materials it has."""
    declared = (scene.info or {}).get("methods")
    if declared is not None:
        return tuple(declared)
    return tuple(m.name for m in builtin().values() if m.applies_to(scene))
