"""Mutation tests: deliberate faults must make the shipped gate (`reports/thresholds.toml`) fail,
and the unmodified renderer must pass the same bounds.

Each fault is injected into the real renderer: a textual mutation of the GLSL a pass compiles
(applied where ``renderer.glsl`` reads the file, and asserted to apply, so a refactor cannot
silently turn a mutation into a no-op), a test double of a uniform, or a setting. The
comparisons run at the report's own resolution and reference spp, so the bounds judged are
exactly the shipped ones.
"""
from __future__ import annotations

from pathlib import Path

import pytest

import renderer.glsl as glsl
from reports import schema, thresholds
from reports.compare import compare

BOUNDS = thresholds.load(thresholds.DEFAULT_FILE)


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    # References are shared by every test of the module (they do not depend on the mutation).
    return tmp_path_factory.mktemp("mutation-cache")


def gate(scene: str, method: str, cache_dir, settings=None) -> list:
    cmp = compare(scene, method, settings=settings, cache_dir=cache_dir, repeats=1, warmup=0)
    report = schema.new_report([cmp.record], scenes={}, generated={})
    bounds = [b for b in BOUNDS if b.scene == scene and b.method == method]
    assert bounds, f"the shipped thresholds gate no {scene} x {method}"
    return thresholds.judge(bounds, report)


class GlslMutation:
    """Replace ``old`` by ``new`` in one GLSL file as the renderer loads it."""

    def __init__(self, monkeypatch, filename: str, old: str, new: str):
        self.path = (glsl.ROOT / filename).resolve()
        assert old in self.path.read_text(), f"mutation no longer applies to {filename}"
        self.applied = 0
        original = glsl._expand

        def mutated(path: Path, seen: set) -> str:
            text = original(path, seen)
            if Path(path).resolve() == self.path and old in text:
                self.applied += 1
                return text.replace(old, new)
            return text

        monkeypatch.setattr(glsl, "_expand", mutated)


MUTATIONS = {
    "ssdo-indirect-dropped": ("cornell", "ssdo", "ssdo/ssdo.frag",
                              "o_indirect = vec4(rho * bounce * inv_n, 1.0);",
                              # min(.., 0): zero, without letting the compiler drop the inputs
                              "o_indirect = vec4(min(rho * bounce * inv_n, vec3(0.0)), 1.0);"),
    "flipped-normals": ("cornell", "direct", "gbuffer/gbuffer.frag",
                        "o_normal = vec4(n, 1.0);", "o_normal = vec4(-n, 1.0);"),
    "shadows-off": ("cornell", "direct", "direct/direct.frag",
                    # max(.., 1.0): every light unshadowed, while the shadow atlas stays bound
                    "float v = visibility(l, p, n, to_light, pos.w);",
                    "float v = max(visibility(l, p, n, to_light, pos.w), 1.0);"),
}


@pytest.mark.parametrize("scene, method", sorted({(m[0], m[1]) for m in MUTATIONS.values()} |
                                                 {("cornell", "ssao"), ("mirror-floor", "ssr-hiz")}))
def test_unmodified_renderer_passes_the_gate(scene, method, cache_dir):
    outcomes = gate(scene, method, cache_dir)
    assert all(o.passed for o in outcomes), [o.message for o in outcomes if not o.passed]


@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_glsl_mutation_fails_the_gate(name, monkeypatch, cache_dir):
    scene, method, filename, old, new = MUTATIONS[name]
    mutation = GlslMutation(monkeypatch, filename, old, new)
    outcomes = gate(scene, method, cache_dir)
    assert mutation.applied, "the mutated shader was never compiled"
    assert any(not o.passed for o in outcomes), f"{name} passed every bound"


def test_ssao_radius_doubled_fails_the_gate(monkeypatch, cache_dir):
    """A test double of SSAO's radius uniform: the shader samples twice the ground truth's r."""
    import renderer.ssao as ssao

    original = ssao.screen.set_uniforms

    def doubled(prog, camera, width, height, settings):
        original(prog, camera, width, height, {**settings, "radius": 2 * settings["radius"]})

    monkeypatch.setattr(ssao.screen, "set_uniforms", doubled)
    outcomes = gate("cornell", "ssao", cache_dir)
    assert any(not o.passed for o in outcomes)


def test_ssr_without_thickness_fails_the_gate(cache_dir):
    """Every depth sample treated as infinitely thick: reflections of surfaces the ray passes
    behind (a setting, as a user could get wrong)."""
    outcomes = gate("mirror-floor", "ssr-hiz", cache_dir, settings={"infinite_thickness": "true"})
    assert any(not o.passed for o in outcomes)
