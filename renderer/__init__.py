"""moderngl (headless EGL) renderer: G-buffer, shadowed direct light, SSAO, SSDO, SSR.

Entry points (imported lazily, so ``import renderer.frame`` stays free of GL):
``renderer.render(scene_data, method, settings)``, ``renderer.Renderer`` (GL objects kept for
repeated renders), ``renderer.RenderResult``; the methods: :mod:`renderer.registry`.
"""

_LAZY = {"render": "pipeline", "Renderer": "pipeline", "RenderResult": "pipeline",
         "pass_names": "pipeline"}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'renderer' has no attribute {name!r}")
