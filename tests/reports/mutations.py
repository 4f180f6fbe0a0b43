"""Deliberate faults in the real renderer, each of which the shipped gate must catch.

A fault is a textual mutation of the GLSL a pass compiles (applied where ``renderer.glsl`` reads
the file; :func:`apply` asserts the text is there, and the run counts how often the mutated file
was compiled, so a refactor cannot silently turn a mutation into a no-op), or a change of a
uniform or a setting's default, as a user's code could get them wrong. They are applied inside
a real ``ssgi`` process by ``tests/reports/mutant_cli.py``.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Mutation:
    scene: str  # the built-in scene whose report must fail
    method: str  # the comparison whose bounds must catch it
    why: str
    glsl: tuple[str, str, str] | None = None  # (file under renderer/, old text, new text)
    # A fault the image gate cannot see at its margins, and the test that catches it instead.
    caught_by: str | None = None


MUTATIONS = {
    "ssdo-indirect-dropped": Mutation(
        "cornell", "ssdo", "SSDO's bounce never reaches the output",
        ("ssdo/ssdo.frag", "o_indirect = vec4((lambert ? rho * bounce : bounce) * inv_n, 1.0);",
         # min(.., 0): zero, without letting the compiler drop the inputs
         "o_indirect = vec4(min((lambert ? rho * bounce : bounce) * inv_n, vec3(0.0)), 1.0);")),
    "flipped-normals": Mutation(
        "cornell", "direct", "the G-buffer's normals point into the surfaces",
        ("gbuffer/gbuffer.frag", "o_normal = vec4(n, 1.0);", "o_normal = vec4(-n, 1.0);")),
    "shadows-off": Mutation(
        "cornell", "direct", "every light unshadowed, while the shadow atlas stays bound",
        ("direct/direct.frag", "float v = visibility(l, p, n, ng, to_light, pos.w, u_pcf_taps);",
         "float v = max(visibility(l, p, n, ng, to_light, pos.w, u_pcf_taps), 1.0);")),
    "env-shadows-off": Mutation(
        "env-sky", "direct", "the environment's regions cast no shadow (its light unshadowed), "
        "while their tiles are still rendered",
        ("direct/direct.frag", "float v = visibility(l, p, n, ng, to_light, pos.w, u_env_pcf_taps);",
         "float v = max(visibility(l, p, n, ng, to_light, pos.w, u_env_pcf_taps), 1.0);")),
    "ssdo-do-regions-open": Mutation(
        "env-sky", "ssdo-do", "SSDO's directional occlusion marches the environment's regions "
        "but counts every one open",
        ("ssdo/ssdo.frag",
         "float v = march(u_position, u_normal, p, n, d, jitter, hit) == 0 ? 1.0 : 0.0;",
         "float v = march(u_position, u_normal, p, n, d, jitter, hit) == 0 ? 1.0 : 1.0;")),
    "ssao-radius-doubled": Mutation(
        "cornell", "ssao", "SSAO samples twice the radius the ground truth was rendered with"),
    "ssr-infinite-thickness": Mutation(
        "mirror-floor", "ssr-hiz", "every depth sample occludes all depths behind it: "
        "reflections of surfaces the ray passes behind"),
    "ssdo-sender-read-at-receiver": Mutation(
        "cornell", "ssdo", "SSDO reads the sender's direct light at the receiver's own pixel: "
        "no colour bleeds",
        ("ssdo/ssdo.frag", "vec3 lq = texelFetch(u_direct_diffuse, hit, 0).rgb;",
         "vec3 lq = texelFetch(u_direct_diffuse, ivec2(gl_FragCoord.xy), 0).rgb;")),
    # Measured: mirror-floor's relMSE against the screen-bound layer moves 0.0372 -> 0.0383
    # (+2.8 %), far inside the gate's 25 % margin; the shading test sees every pixel.
    "ssr-hit-pixel-off-by-one": Mutation(
        "mirror-floor", "ssr-hiz", "SSR shades the pixel below the one its ray hit",
        ("ssr/ssr.comp", "sum += weight * texelFetch(u_direct_diffuse, h.cell, 0).rgb",
         "sum += weight * texelFetch(u_direct_diffuse, h.cell + ivec2(0, 1), 0).rgb"),
        caught_by="tests/renderer/test_ssr_pass.py::"
                  "test_a_mirror_pixel_shows_the_direct_light_of_the_pixel_its_ray_hit"),
    "albedo-channels-swapped": Mutation(
        "cornell", "direct", "the G-buffer writes the diffuse albedo as BGR",
        ("gbuffer/gbuffer.frag", "max(diffuse, vec3(0.0))", "max(diffuse.bgr, vec3(0.0))")),
    "ssao-thickness-ignored": Mutation(
        "cornell", "ssao", "SSAO's occluders have infinite thickness: whatever stands in front "
        "of a sample darkens it",
        ("common/screen.glsl", "depth_gap < u_thickness * u_radius",
         "depth_gap < u_thickness * u_radius + 1e30")),  # the uniform stays live
    "ssr-glossy-as-mirror": Mutation(
        "glossy-ramp", "ssr-hiz", "SSR ignores roughness: every glossy ray is the mirror ray",
        ("ssr/ssr.comp", "vec3 mh = delta ? vec3(0.0, 0.0, 1.0) : ggx_sample_visible(wo_l, alpha, u);",
         "vec3 mh = delta ? vec3(0.0, 0.0, 1.0) : ggx_sample_visible(wo_l, alpha * 1e-4, u);")),
    "gtao-cosine-dropped": Mutation(
        "ao-corner", "gtao", "GTAO takes the unoccluded fraction of each slice's angle instead of "
        "the cosine-weighted integral between its horizons",
        ("gtao/gtao.frag", "visibility += np_len * (arc0 + arc1);",
         "visibility += np_len * (arc0 + arc1) * 0.0 + (a1 - a0) / M_PI;")),
    "ssgi-uniform-directions": Mutation(
        "corner-bleed", "ssgi", "ray-traced SSGI draws its directions uniformly over the "
        "hemisphere but still weighs them as cosine-distributed (a pdf that does not match)",
        ("raygi/ssgi.comp", "vec3 wo = cosine_hemisphere(u);",
         "vec3 wo = cosine_hemisphere(vec2(1.0 - u.x * u.x, u.y));")),
}


def apply(name: str) -> dict:
    """Install mutation ``name`` in this process; returns a counter of compiled mutated files."""
    m = MUTATIONS[name]
    applied = {"count": 0}
    if m.glsl is not None:
        import renderer.glsl as glsl

        filename, old, new = m.glsl
        path = (glsl.ROOT / filename).resolve()
        assert old in path.read_text(), f"mutation {name} no longer applies to {filename}"
        original = glsl._expand
        # An expansion made before the mutation would be served from the cache unmutated.
        glsl._EXPANDED.clear()

        def mutated(p: Path, seen: set, *rest) -> str:  # rest: as glsl._expand takes them
            text = original(p, seen, *rest)
            if Path(p).resolve() == path and old in text:
                applied["count"] += 1
                return text.replace(old, new)
            return text

        glsl._expand = mutated
    elif name == "ssao-radius-doubled":
        import types

        import renderer.ssao as ssao

        # SSAO's own view of renderer.screen: SSDO calls the same set_uniforms, and must not
        # count (or double) here.
        shared = ssao.screen
        own = types.ModuleType(shared.__name__)
        own.__dict__.update(vars(shared))

        def doubled(prog, camera, width, height, settings):
            applied["count"] += 1
            shared.set_uniforms(prog, camera, width, height,
                                {**settings, "radius": 2 * settings["radius"]})

        own.set_uniforms = doubled
        ssao.screen = own
    elif name == "ssr-infinite-thickness":
        from renderer.ssr import pass_

        s = pass_.SETTINGS["infinite_thickness"]
        pass_.SETTINGS["infinite_thickness"] = dataclasses.replace(s, default=True)
        original = pass_.SSRPass._uniforms

        def counted(self, camera):
            applied["count"] += bool(self.settings["infinite_thickness"])  # a pass that used it
            return original(self, camera)

        pass_.SSRPass._uniforms = counted
    else:
        raise KeyError(name)
    return applied
