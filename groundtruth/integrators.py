"""Custom Mitsuba integrators: ambient occlusion, one-bounce indirect light with blame AOVs, and
environment light split by what blocks it.

All are vectorised Python ``mi.SamplingIntegrator`` subclasses (no per-lane Python branching),
so they JIT-compile in the ``llvm``/``cuda`` variants and also run, slowly, in ``scalar_rgb``.
They are registered under ``ssgi_ao``, ``ssgi_indirect1`` and ``ssgi_env`` by :func:`register`
once the variant is set.

``ssgi_ao`` (AOV ``ao.Y``)
    At the first hit p one cosine-weighted direction about the shading normal, flipped to the
    side the camera sees; AO is 1 when no surface is hit within ``radius`` of p, else 0.
    Background pixels are 0. The pixel value is the fraction of unoccluded directions.

``ssgi_indirect1`` (12 elementary parts, see :mod:`groundtruth.layers`)
    At p one BSDF sample (``bsdf.sample``, all lobes) gives a ray to q and Mitsuba's weight
    w = f cos / pdf, f and pdf those of the whole mixture of lobes. Each lobe gets its own
    f cos over that mixture pdf: diffuse w f_d / (f_d + f_g), glossy the rest, where f_d and
    f_g are ``bsdf.eval`` at the sampled direction with ``ctx.type_mask`` set to the diffuse
    and to the glossy flags (:func:`lobe_split_eval`: ``principled`` ignores the mask, so its
    diffuse lobe is computed from its attributes, :func:`principled_diffuse`). Labelling a sample by the lobe it sampled is wrong wherever the
    weight mixes lobes: ``roughplastic`` returns (f_d + f_g) cos / pdf for either lobe (issue
    13: at alpha 0.3 and 60 degrees that put 8 % too much light into glossy). The ratio form
    equals f_d cos / pdf, but keeps the lobes adding up to Mitsuba's own weight exactly and a
    one-lobe BSDF's other layer exactly 0. A delta-sampled direction is all glossy: the other
    lobes have measure zero there, as a delta lobe has everywhere else.

    At q the direct light only: emitter sampling with a shadow ray (delta lights included)
    plus BSDF sampling that hits an emitter, combined with the power heuristic exactly as
    Mitsuba's ``path`` integrator does; q's own emission is not counted (that is direct light
    at p). A ray that escapes from p is not indirect light at all. In expectation this equals
    ``path`` with ``max_depth=3`` minus ``path`` with ``max_depth=2`` (the tests check it).

    Blame of q (camera position c):
    * ``offscreen``: q is outside the camera frustum (outside the film, behind the camera,
      nearer than ``near_clip`` or beyond ``far_clip``), by the sensor's own projection
      (``sensor.sample_direction``);
    * ``hidden``: inside the frame but not what the camera sees there: a surface lies on the
      segment from the camera to q (from the near plane on, as the camera's own rays) before
      ``(1 - DEPTH_TOLERANCE) * |c - q|``, or c and p lie
      on opposite sides of q's surface (the camera sees q's back side, not the light q sends
      to p);
    * ``visible``: otherwise.
    Distance: ``near`` when ``|p - q| < radius``, else ``far``.

``ssgi_env`` (the layers of :data:`groundtruth.layers.ENV_LAYERS`)
    Environment light reflected at p by its diffuse lobes (:func:`lobe_split_eval`), two
    strategies MIS-combined with the power heuristic: the environment emitter's own
    sampling and cosine-weighted directions. Each direction d is classified by the first
    surface along it (q at distance t): none, the light arrives (``env.diffuse``, the truth);
    t < radius, it is blocked near, by an occluder whose blame (visible, offscreen, hidden) is
    q's as seen from the camera (a surface in front of q, no side test: a depth buffer holds an
    occluder whichever side faces p); t >= radius, blocked far. The layers then say what a
    visibility test within r would let through, and what a screen would.

Blame of q is shared by ``ssgi_indirect1`` and ``ssgi_env`` (:func:`register`'s
``camera_blame``).
"""
from __future__ import annotations

from .layers import ELEMENTARY, ENV_LAYERS, SCREEN, SCREEN_ELEMENTARY

#: Relative depth tolerance of the camera-to-q visibility test (0.1 % of the distance).
DEPTH_TOLERANCE = 1e-3
AO_NAME, INDIRECT1_NAME, ENV_NAME = "ssgi_ao", "ssgi_indirect1", "ssgi_env"
AO_AOV = "ao.Y"
#: Bumped whenever an integrator's estimate changes, so cached references re-render.
VERSIONS = {"full": 1, "direct": 1, "ao": 1, "indirect1": 4, "env": 3}

_registered: set[str] = set()


def elementary_aov_names() -> list[str]:
    """The partition's 12 parts, then the 4 screen-bound ones, 3 channels each."""
    parts = [".".join(p) for p in ELEMENTARY]
    parts += [f"{lobe}.{SCREEN}.{d}" for lobe, d in SCREEN_ELEMENTARY]
    return [f"{p}.{c}" for p in parts for c in "RGB"]


N_AOVS = 3 * (len(ELEMENTARY) + len(SCREEN_ELEMENTARY))


def is_principled(bsdf, active):
    """Lanes whose BSDF is ``principled``: the one BSDF with a clearcoat, a specular
    transmission and a flatness (principledthin has no clearcoat)."""
    return (active & bsdf.has_attribute("clearcoat") & bsdf.has_attribute("spec_trans")
            & bsdf.has_attribute("flatness"))


def principled_diffuse(mi, bsdf, si, wo, active):
    """principled's diffuse lobe times cos(theta_o) at (si.wi, wo): the Burley diffuse with
    retro-reflection, blended to the fake subsurface by flatness, plus the sheen, as
    principled.cpp evaluates them. Its own ``eval`` ignores the context's lobe mask
    (``BSDFFlags.Diffuse`` and ``Glossy`` both return the whole BSDF, measured on 3.9.1),
    so the split is made here from its attributes."""
    import drjit as dr

    def attr(name):
        return bsdf.eval_attribute_1(name, si, active)

    base = bsdf.eval_attribute("base_color", si, active)
    roughness, metallic, spec_trans = attr("roughness"), attr("metallic"), attr("spec_trans")
    flatness, sheen, sheen_tint = attr("flatness"), attr("sheen"), attr("sheen_tint")
    # Reflection on either side: a twosided wrapper (which passes the attributes through)
    # hands principled both directions mirrored to the front; a one-sided principled's back
    # is cut to its whole BSDF, 0, in lobe_split_eval.
    cos_i, cos_o = dr.abs(si.wi.z), dr.abs(wo.z)
    on = active & (si.wi.z * wo.z > 0.0)
    wi, wo = mi.Vector3f(si.wi.x, si.wi.y, cos_i), mi.Vector3f(wo.x, wo.y, cos_o)
    weight = (1.0 - metallic) * (1.0 - spec_trans)

    def schlick(c):
        return dr.power(dr.clip(1.0 - c, 0.0, 1.0), 5.0)

    fi, fo = schlick(cos_i), schlick(cos_o)
    cos_d = dr.dot(dr.normalize(wi + wo), wo)
    rr = 2.0 * roughness * dr.square(cos_d)
    lobe = (1.0 - 0.5 * fi) * (1.0 - 0.5 * fo) + rr * (fo + fi + fo * fi * (rr - 1.0))
    fss = dr.lerp(1.0, 0.5 * rr, fo) * dr.lerp(1.0, 0.5 * rr, fi)
    subsurface = 1.25 * (fss * (1.0 / (cos_o + cos_i) - 0.5) + 0.5)
    lobe = dr.lerp(lobe, subsurface, flatness)
    value = base * (weight * cos_o * dr.inv_pi * lobe)
    lum = mi.luminance(base) if not mi.is_spectral else mi.luminance(base, si.wavelengths)
    tint = dr.select(lum > 0.0, base / dr.maximum(lum, 1e-30), mi.Spectrum(1.0))
    sheen_c = dr.lerp(mi.Spectrum(1.0), tint, sheen_tint)
    value += sheen * (1.0 - metallic) * schlick(dr.abs(cos_d)) * sheen_c * cos_o
    return dr.select(on & (weight + sheen > 0.0), value, mi.Spectrum(0.0))


def lobe_split_eval(mi, bsdf, si, wo, active, lobe: str):
    """``bsdf.eval`` of the ``"diffuse"`` or the ``"glossy"`` lobes only, principled's split
    made by :func:`principled_diffuse`."""
    import drjit as dr

    flags = mi.BSDFFlags.Diffuse if lobe == "diffuse" else mi.BSDFFlags.Glossy
    masked = bsdf.eval(mi.BSDFContext(mi.TransportMode.Radiance, flags), si, wo, active)
    principled = is_principled(bsdf, active)
    if mi.variant().startswith("scalar") and not principled:
        return masked
    # masked is the whole BSDF here; the diffuse lobe never exceeds it (a rounding, or the
    # back of a one-sided principled, where the whole is 0)
    diffuse = dr.minimum(principled_diffuse(mi, bsdf, si, wo, principled), masked)
    if lobe == "diffuse":
        split = diffuse
    else:  # the rest of the whole: the specular reflection and transmission, the clearcoat
        split = masked - diffuse
    return dr.select(principled, split, masked)


def register(mi) -> None:
    """Register both integrators for the current variant (idempotent per variant)."""
    variant = mi.variant()
    if variant in _registered:
        return
    import drjit as dr

    scalar = variant.startswith("scalar")

    def NOT(m):
        # In scalar variants masks are Python bools, for which ~ is an integer operation.
        return (not m) if scalar else ~m

    def mis_weight(pdf_a, pdf_b):
        a2 = dr.square(pdf_a)
        w = a2 / dr.maximum(a2 + dr.square(pdf_b), 1e-30)  # 0 when both are 0
        return dr.select(dr.isfinite(w), w, 0.0)

    def lobe_eval(bsdf, si, wo, active, lobe):
        return lobe_split_eval(mi, bsdf, si, wo, active, lobe)

    def camera_blame(scene, q, ok, near_clip, tolerance):
        """(in the frame, nothing in front of q from the camera, q -> camera, its length)."""
        sensor = scene.sensors()[0]
        it = dr.zeros(mi.Interaction3f)
        it.p = q.p
        ds, cam_w = sensor.sample_direction(it, mi.Point2f(0.5), ok)
        in_frame = ok & (cam_w[0] > 0.0)
        cam = ds.p
        to_cam = cam - q.p
        dist = dr.norm(to_cam)
        d = -to_cam / dist
        # From the near plane, as the camera's own rays: nearer geometry is clipped away.
        forward = sensor.world_transform() @ mi.Vector3f(0.0, 0.0, 1.0)
        t_near = near_clip / dr.maximum(dr.dot(d, forward), 1e-6)
        probe = mi.Ray3f(cam + d * t_near, d)
        probe.maxt = dist * (1.0 - tolerance) - t_near
        occluded = scene.ray_test(probe, in_frame)
        return in_frame, in_frame & NOT(occluded), to_cam, dist

    class AOIntegrator(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.radius = float(props.get("radius", 0.5))

        def sample(self, scene, sampler, ray, medium=None, active=True):
            si = scene.ray_intersect(ray, active)
            valid = active & si.is_valid()
            local = mi.warp.square_to_cosine_hemisphere(sampler.next_2d(valid))
            side = dr.select(si.wi.z < 0, -1.0, 1.0)  # the side of the surface the camera sees
            d = si.sh_frame.to_world(local) * side
            probe = si.spawn_ray(d)
            probe.maxt = self.radius
            occluded = scene.ray_test(probe, valid)
            ao = dr.select(valid & NOT(occluded), 1.0, 0.0)
            return mi.Spectrum(ao), valid, [mi.Float(ao)]

        def aov_names(self):
            return [AO_AOV]

        def to_string(self):
            return f"AOIntegrator[radius={self.radius}]"

    class Indirect1Integrator(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.radius = float(props.get("radius", 0.5))
            self.tolerance = float(props.get("depth_tolerance", DEPTH_TOLERANCE))
            self.near_clip = float(props.get("near_clip", 0.0))

        def _direct_at(self, scene, sampler, si, ray, active):
            """Direct light leaving si towards -ray.d (emitter + BSDF sampling, MIS)."""
            if scalar and not active:  # scalar: no null-BSDF calls for a missed ray
                return mi.Spectrum(0.0)
            ctx = mi.BSDFContext()
            bsdf = si.bsdf(ray)
            active_em = active & mi.has_flag(bsdf.flags(), mi.BSDFFlags.Smooth)
            ds, em_weight = scene.sample_emitter_direction(si, sampler.next_2d(active_em), True,
                                                           active_em)
            active_em &= ds.pdf != 0.0
            wo = si.to_local(ds.d)
            val, pdf = bsdf.eval_pdf(ctx, si, wo, active_em)
            mis_em = dr.select(ds.delta, 1.0, mis_weight(ds.pdf, pdf))
            result = dr.select(active_em, em_weight * val * mis_em, mi.Spectrum(0.0))

            bs, bs_weight = bsdf.sample(ctx, si, sampler.next_1d(active), sampler.next_2d(active),
                                        active)
            active_bs = active & (bs.pdf > 0.0)
            ray2 = si.spawn_ray(si.to_world(bs.wo))
            si2 = scene.ray_intersect(ray2, active_bs)
            emitter = si2.emitter(scene, active_bs)
            active_bs &= emitter != None  # noqa: E711 - a Dr.Jit pointer comparison
            if scalar and not active_bs:
                return result
            delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            ds2 = mi.DirectionSample3f(scene, si2, si)
            em_pdf = dr.select(delta, 0.0,
                               scene.pdf_emitter_direction(si, ds2, active_bs & NOT(delta)))
            le = emitter.eval(si2, active_bs) * mis_weight(bs.pdf, em_pdf)
            result += dr.select(active_bs, bs_weight * le, mi.Spectrum(0.0))
            return result

        @staticmethod
        def _diffuse_share(bsdf, si, bs, active):
            """Per channel, the diffuse lobes' part of the sample weight: f_d / (f_d + f_g).

            Not f_d cos / pdf itself: a GGX lobe's sample weight (roughconductor's F G1) is not
            computed as eval / pdf, and near alpha = 0 the two differ per sample by up to 300 %
            (measured at alpha 0, their means agreeing); the ratio leaves the total Mitsuba's
            own weight, and is exactly 0 or 1 where only one lobe is non-zero.
            """
            delta = mi.has_flag(bs.sampled_type, mi.BSDFFlags.Delta)
            smooth = active & NOT(delta)
            f_d = lobe_eval(bsdf, si, bs.wo, smooth, "diffuse")
            f_g = lobe_eval(bsdf, si, bs.wo, smooth, "glossy")
            f = f_d + f_g
            # Where both vanish the weight should too; label it by the sampled lobe so that the
            # lobes still add up to the total whatever a plugin's eval does there.
            sampled = dr.select(mi.has_flag(bs.sampled_type, mi.BSDFFlags.Diffuse), 1.0, 0.0)
            share = dr.select(f > 0.0, f_d / dr.maximum(f, 1e-30), mi.Spectrum(sampled))
            return dr.select(smooth, share, mi.Spectrum(0.0))

        def sample(self, scene, sampler, ray, medium=None, active=True):
            ctx = mi.BSDFContext()
            si = scene.ray_intersect(ray, active)
            valid = active & si.is_valid()
            if scalar and not valid:
                return mi.Spectrum(0.0), False, [0.0] * N_AOVS
            bsdf = si.bsdf(ray)
            bs, weight = bsdf.sample(ctx, si, sampler.next_1d(valid), sampler.next_2d(valid),
                                     valid)
            ok = valid & (bs.pdf > 0.0)
            ray_q = si.spawn_ray(si.to_world(bs.wo))
            q = scene.ray_intersect(ray_q, ok)
            ok &= q.is_valid()
            if scalar and not ok:
                return mi.Spectrum(0.0), valid, [0.0] * N_AOVS
            share = self._diffuse_share(bsdf, si, bs, ok)
            light = weight * self._direct_at(scene, sampler, q, ray_q, ok)
            light = dr.select(ok & dr.all(dr.isfinite(light)), light, mi.Spectrum(0.0))
            lobe_light = {"diffuse": light * share}
            lobe_light["glossy"] = light - lobe_light["diffuse"]

            # Blame: where is q for the camera?
            in_frame, seen, to_cam, dist = camera_blame(scene, q, ok, self.near_clip,
                                                        self.tolerance)
            same_side = dr.dot(q.n, to_cam) * dr.dot(q.n, si.p - q.p) > 0.0
            visible = seen & same_side
            hidden = in_frame & NOT(visible)
            near = q.t < self.radius

            aovs = []
            for lobe, blame, distance in ELEMENTARY:
                m = {"visible": visible, "hidden": hidden, "offscreen": NOT(in_frame)}[blame]
                m = m & (near if distance == "near" else NOT(near))
                part = dr.select(m, lobe_light[lobe], mi.Spectrum(0.0))
                aovs += [part[0], part[1], part[2]]
            # Screen-bound: the same path weight, q's radiance as the screen holds it.
            held = self._screen_radiance(scene, sampler, q, to_cam / dist, visible)
            held = dr.select(visible & dr.all(dr.isfinite(held)), held, mi.Spectrum(0.0))
            w_d = weight * share
            lobe_screen = {"diffuse": w_d * held, "glossy": (weight - w_d) * held}
            for lobe, distance in SCREEN_ELEMENTARY:
                m = visible & (near if distance == "near" else NOT(near))
                part = dr.select(m, lobe_screen[lobe], mi.Spectrum(0.0))
                aovs += [part[0], part[1], part[2]]
            return light, valid, aovs

        def _screen_radiance(self, scene, sampler, q, to_cam, active):
            """The default sender model: what a rasterizer's direct pass holds at q's pixel.
            q's diffuse lobe lit by the scene's lights, the environment included (the direct
            pass shadows it too), with a shadow ray (emitter sampling alone, which is unbiased
            for every light kind), evaluated towards the camera; q's glossy direct light and
            its emission are not on the screen as diffuse light."""
            if scalar and not active:
                return mi.Spectrum(0.0)
            bsdf = q.bsdf()
            ds, em_weight = scene.sample_emitter_direction(q, sampler.next_2d(active), True,
                                                           active)
            active = active & (ds.pdf != 0.0)
            seen = mi.SurfaceInteraction3f(q)
            seen.wi = q.to_local(to_cam)
            val = lobe_eval(bsdf, seen, q.to_local(ds.d), active, "diffuse")
            return dr.select(active, em_weight * val, mi.Spectrum(0.0))

        def aov_names(self):
            return elementary_aov_names()

        def to_string(self):
            return f"Indirect1Integrator[radius={self.radius}, tolerance={self.tolerance}]"

    class EnvIntegrator(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.radius = float(props.get("radius", 0.5))
            self.tolerance = float(props.get("depth_tolerance", DEPTH_TOLERANCE))
            self.near_clip = float(props.get("near_clip", 0.0))

        def sample(self, scene, sampler, ray, medium=None, active=True):
            env = scene.environment()
            si = scene.ray_intersect(ray, active)
            valid = active & si.is_valid()
            zero = [0.0] * (3 * len(ENV_LAYERS))
            if env is None or (scalar and not valid):
                return mi.Spectrum(0.0), valid, zero
            bsdf = si.bsdf(ray)
            side = dr.select(si.wi.z < 0, -1.0, 1.0)  # the side of the surface the camera sees
            # Strategy 1: the environment's own importance sampling.
            ds, em_w = env.sample_direction(si, sampler.next_2d(valid), valid)
            ok_em = valid & (ds.pdf > 0.0)
            wo_em = si.to_local(ds.d)
            pdf_cos_em = dr.maximum(wo_em.z * side, 0.0) * dr.inv_pi
            f_em = lobe_eval(bsdf, si, wo_em, ok_em, "diffuse")
            w_em = em_w * f_em * mis_weight(ds.pdf, pdf_cos_em)
            # Strategy 2: cosine-weighted directions on the seen side.
            local = mi.warp.square_to_cosine_hemisphere(sampler.next_2d(valid))
            local.z *= side
            d_cos = si.to_world(local)
            pdf_cos = dr.abs(local.z) * dr.inv_pi
            seen = dr.zeros(mi.SurfaceInteraction3f)
            seen.wi = -d_cos
            seen.p = si.p
            le = env.eval(seen, valid)
            probe_ds = dr.zeros(mi.DirectionSample3f)
            probe_ds.d = d_cos
            pdf_env = env.pdf_direction(si, probe_ds, valid)
            ok_cos = valid & (pdf_cos > 0.0)
            f_cos = lobe_eval(bsdf, si, local, ok_cos, "diffuse")
            w_cos = le * f_cos / dr.maximum(pdf_cos, 1e-30) * mis_weight(pdf_cos, pdf_env)

            sums = [mi.Spectrum(0.0) for _ in ENV_LAYERS]
            truth = mi.Spectrum(0.0)
            for d, w, ok in ((ds.d, w_em, ok_em), (d_cos, w_cos, ok_cos)):
                w = dr.select(ok & dr.all(dr.isfinite(w)), w, mi.Spectrum(0.0))
                q = scene.ray_intersect(si.spawn_ray(d), ok)
                hit = ok & q.is_valid()
                near = hit & (q.t < self.radius)
                in_frame, seen_q, _, _ = camera_blame(scene, q, near, self.near_clip,
                                                      self.tolerance)
                offscreen = near & NOT(in_frame)
                hidden = in_frame & NOT(seen_q)
                zero_s = mi.Spectrum(0.0)
                parts = {
                    "env.diffuse": dr.select(NOT(hit), w, zero_s),
                    "env.diffuse.near": dr.select(NOT(near), w, zero_s),
                    "env.diffuse.offscreen.near": dr.select(offscreen, -w, zero_s),
                    "env.diffuse.hidden.near": dr.select(hidden, -w, zero_s),
                    "env.diffuse.visible.near": dr.select(NOT(near) | offscreen | hidden, w,
                                                          zero_s),
                    "env.diffuse.unshadowed": w,
                }
                for i, name in enumerate(ENV_LAYERS):
                    sums[i] += parts[name]
                truth += parts["env.diffuse"]
            aovs = []
            for part in sums:
                aovs += [part[0], part[1], part[2]]
            return truth, valid, aovs

        def aov_names(self):
            return [f"{name}.{c}" for name in ENV_LAYERS for c in "RGB"]

        def to_string(self):
            return f"EnvIntegrator[radius={self.radius}]"

    mi.register_integrator(AO_NAME, lambda props: AOIntegrator(props))
    mi.register_integrator(ENV_NAME, lambda props: EnvIntegrator(props))
    mi.register_integrator(INDIRECT1_NAME, lambda props: Indirect1Integrator(props))
    _registered.add(variant)
