"""``ssgi reference``: render (or fetch from the cache) Mitsuba references of a scene."""
from __future__ import annotations

import click

from groundtruth.tasks.cli import cluster_options

from .common import (Failed, NamedPath, check_count, emit_json, is_terminal, parse_res,
                     parse_sets, resolution_option)

COMPONENT_CHOICES = ("full", "direct", "ao", "indirect1", "env", "all")


def _positive(name: str, value):
    from scenes.errors import InputError
    from scenes.model import FLOAT32_MAX

    if value is not None and value <= 0:
        raise InputError(f"--{name} must be > 0; got {value}")
    if isinstance(value, float) and value > FLOAT32_MAX:  # before the cache folder is made
        raise InputError(f"--{name} must fit a 32-bit float (Mitsuba's), at most "
                         f"{FLOAT32_MAX!r}; got {value!r}")
    return value


@click.command("reference")
@click.argument("scene")
@click.option("--component", default="all", metavar="|".join(COMPONENT_CHOICES),
              help="Which component to render (default: all).")
@resolution_option
@click.option("--spp", type=int, default=None,
              help="Samples per pixel in total (default per component; for a built-in scene "
                   "with --footprint centre, fewer where the library's sample plan, "
                   "groundtruth/spp_plan.toml, says the gate needs fewer; rounded up to "
                   "equal passes of a count the scene's sampler takes: the library's "
                   "multijitter renders 35 for 32 per pass, and the count printed is the "
                   "count rendered).")
@click.option("--passes", type=int, default=None,
              help="Independent passes for the variance estimate (default 8).")
@click.option("--seed", type=int, default=0, show_default=True, help="Base seed.")
@click.option("--footprint", default=None, metavar="centre|area",
              help="Pixel footprint: centre (rays through pixel centres; the default, what "
                   "ssgi compare and ssgi report compare with) or area (the box-filtered "
                   "pixel).")
@click.option("--radius", type=float, default=None,
              help="AO / near-far radius (default: the scene's method radius).")
@click.option("--set", "--scene-set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Override a scene <default> parameter (repeatable).")
@click.option("--cache-dir", type=NamedPath(), default=None,
              help="Cache directory (default: $SSGI_CACHE_DIR or the user cache dir).")
@click.option("--force", is_flag=True, help="Re-render even when a valid cache entry exists.")
@click.option("--json", "as_json", is_flag=True, help="Machine-readable summary on stdout.")
@cluster_options
def reference(scene, component, res, spp, passes, seed, footprint, radius, sets, cache_dir,
              force, as_json, scheduler, workers) -> None:
    """Render Mitsuba references of SCENE (built-in name or XML path), cached by content."""
    from groundtruth.footprint import check_footprint
    from groundtruth.layers import COMPONENTS, check_component
    from groundtruth.reference import get_reference
    from groundtruth.render import DEFAULT_PASSES
    from reports.compare import FOOTPRINT
    from scenes import load
    from scenes.errors import InputError

    if component != "all" and component not in COMPONENTS:  # the option's own choices
        raise InputError(f"--component must be one of {', '.join(COMPONENT_CHOICES)}; "
                         f"got {component!r}")
    components = list(COMPONENTS) if component == "all" else [check_component(component)]
    # The default is what the comparisons read, so that this command fills their cache.
    footprint = check_footprint(FOOTPRINT if footprint is None else footprint)
    _positive("spp", spp)
    _positive("radius", radius)
    from groundtruth.render import RADIUS_COMPONENTS

    if radius is not None and not set(components) & set(RADIUS_COMPONENTS):
        # it had been ignored without a word
        raise InputError(f"--radius shapes the {', '.join(RADIUS_COMPONENTS)} components "
                         f"only; --component {component} takes none")
    resolution = parse_res(res)
    parameters = parse_sets(sets)
    from groundtruth.render import MAX_SEED

    check_count("seed", seed, 0, MAX_SEED)
    loaded = load(scene, resolution=resolution, parameters=parameters)
    if component == "all" and not loaded.data.emitters_of("constant", "envmap"):
        components.remove("env")  # nothing to split: no environment emitter
    method_params = {"radius": radius} if radius is not None else None
    summaries = []
    if scheduler is not None or workers is not None:
        summaries = _distributed(loaded, components, scheduler, workers, as_json,
                                 spp=spp, seed=seed, passes=passes, method_params=method_params,
                                 footprint=footprint, cache_dir=cache_dir, force=force)
    else:
        for comp in components:
            with _progress(f"{loaded.name} {comp}", passes or DEFAULT_PASSES) as progress:
                ref = get_reference(loaded, comp, spp=spp, seed=seed, passes=passes,
                                    method_params=method_params, footprint=footprint,
                                    cache_dir=cache_dir, force=force, progress=progress)
            summary = _summary(loaded, comp, ref)
            summaries.append(summary)
            if not as_json:
                click.echo(_line(summary))
    if as_json:
        emit_json({"references": summaries})


def _summary(loaded, comp: str, ref) -> dict:
    return {"scene": loaded.name, "component": comp, "cache": "hit" if ref.cache_hit else "miss",
            "resolution": list(ref.resolution), "spp": int(ref.meta["spp"]),
            "passes": int(ref.meta["passes"]), "seed": int(ref.meta["seed"]),
            "footprint": ref.footprint,
            "render_seconds": ref.render_seconds, "load_seconds": ref.load_seconds,
            "samples_per_second": ref.samples_per_second, "variant": ref.meta["variant"],
            "layers": list(ref.names), "path": str(ref.path)}


def _distributed(loaded, components, scheduler, workers, as_json, *, force, **kwargs):
    """Every component's miss on the cluster at once; lines in component order."""
    from groundtruth.reference import prepare
    from groundtruth.tasks import open_executor
    from groundtruth.tasks.pipeline import resolve_references
    from groundtruth.tasks.progress import monitor_for_terminal

    prepared = [prepare(loaded, comp, **kwargs) for comp in components]
    with open_executor(scheduler, workers) as executor:
        refs = resolve_references(prepared, executor=executor, force=force,
                                  monitor=monitor_for_terminal(lambda p: p.settings.component))
    summaries, failures = [], []
    for comp, ref in zip(components, refs):
        if isinstance(ref, Exception):
            failures.append(str(ref))
            continue
        summaries.append(_summary(loaded, comp, ref))
        if not as_json:
            click.echo(_line(summaries[-1]))
    if failures:
        if as_json:
            emit_json({"references": summaries})
        raise Failed("; ".join(failures))
    return summaries


def _line(s: dict) -> str:
    w, h = s["resolution"]
    timing = (f"rendered in {s['render_seconds']:.2f} s" if s["cache"] == "miss" else
              f"read in {s['load_seconds']:.3f} s (rendered in {s['render_seconds']:.2f} s)")
    return (f"{s['scene']} {s['component']}: cache {s['cache']}, {w}x{h} x {s['spp']} spp "
            f"({s['passes']} passes), pixel {s['footprint']}, "
            f"{s['samples_per_second'] / 1e6:.2f} M samples/s, "
            f"{timing}, {s['variant']} -> {s['path']}")


class _progress:
    """A rich progress bar over the passes, on a terminal only."""

    def __init__(self, label: str, total: int):
        self.label, self.total, self.bar, self.task = label, total, None, None

    def __enter__(self):
        if not is_terminal():
            return None
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                            TextColumn("{task.completed}/{task.total} passes"),
                            TimeElapsedColumn(), console=Console(stderr=True), transient=True)
        self.bar.start()
        self.task = self.bar.add_task(self.label, total=self.total)
        return self._advance

    def _advance(self, done: int, total: int) -> None:
        self.bar.update(self.task, completed=done, total=total)

    def __exit__(self, *exc):
        if self.bar is not None:
            self.bar.stop()
        return False
