"""Prints the renderer's parity figures (the numbers the tests' bounds come from).

    .venv/bin/python tests/renderer/measure_parity.py [--res 64] [--timing-res 256]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import groundtruth  # noqa: E402
import metrics  # noqa: E402
import mitsuba_ref as M  # noqa: E402
import scenes  # noqa: E402
from renderer.pipeline import Renderer, render  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=64)
    ap.add_argument("--ss", type=int, default=4)
    ap.add_argument("--spp", type=int, default=512)
    ap.add_argument("--timing-res", type=int, default=256)
    a = ap.parse_args()
    res, cache = a.res, tempfile.mkdtemp(prefix="gt-")
    print(f"# G-buffer parity and direct parity at {res}x{res} (direct: rasterizer {a.ss}x "
          f"supersampled, reference {a.spp} spp)")
    print("scene          cover%  depth<=1e-3%  normal<=1deg%  direct relMSE (all / outside mask)  mask%")
    for s in scenes.SCENES:
        L = scenes.load(s.name, resolution=(res, res))
        cam = L.data.camera
        r = Renderer(L.data)
        r.render("direct")
        f = r.frame()
        pos, nrm = f.read("position"), f.read("normal")
        ref = M.aov_gbuffer(L)
        cov_r, cov_m = nrm[..., 3] > 0.5, ref["depth"] > 0
        keep = cov_r & cov_m & ~M.silhouette_mask(ref, cam)
        dist = np.linalg.norm(pos[..., :3], axis=-1) * (1 - cam.near / np.maximum(pos[..., 3], 1e-9))
        rel = np.abs(dist - ref["depth"]) / np.maximum(ref["depth"], 1e-9)
        n_ref = ref["normal"] @ cam.view_matrix()[:3, :3].T
        ang = np.degrees(np.arccos(np.clip(np.sum(n_ref * nrm[..., :3], -1), -1, 1)))
        mapped = any(m.normal_map is not None for m in L.data.materials)
        gt = groundtruth.get_reference(L, "direct", spp=a.spp, footprint="area",
                                       cache_dir=cache).layer("direct")
        k = a.ss
        out = render(L.data, "direct", width=res * k, height=res * k).outputs["direct"]
        out = out.reshape(res, k, res, k, 3).mean(axis=(1, 3))
        vis = M.shadow_visibility(L)
        mask = M.shadow_edges(vis, ref) if vis.shape[-1] else np.zeros((res, res), bool)
        print(f"{s.name:14s} {100 * (cov_r == cov_m).mean():6.2f}  {100 * (rel[keep] <= 1e-3).mean():12.2f}"
              f"  {100 * (ang[keep] <= 1).mean():12.2f}{'*' if mapped else ' '}"
              f"  {metrics.relmse(gt, out):.2e} / {metrics.relmse(gt[~mask], out[~mask]):.2e}"
              f"                 {100 * mask.mean():5.2f}")
    print("(* normal-mapped: Mitsuba's sh_normal is before the normal map; the mapped normal is "
          "checked against Mitsuba's frame in test_normal_map_matches_mitsuba_frame)")
    print(f"\n# SSAO / SSDO at {res}x{res}, references {a.spp} spp, default settings")
    for info in scenes.SCENES:
        if not {"ssao", "ssdo"} & set(info.methods):
            continue
        name = info.name
        L = scenes.load(name, resolution=(res, res))
        rr = Renderer(L.data)
        out = rr.render("all")
        ao_ref = groundtruth.get_reference(L, "ao", spp=a.spp, cache_dir=cache)
        g = ao_ref.layer("ao")[..., :1]
        line = (f"{name:16s} SSAO vs ao: rmse {metrics.rmse(g, out.outputs['ao']):.4f} "
                f"bias {float((out.outputs['ao'] - g).mean()):+.4f} "
                f"(ref floor {np.sqrt(ao_ref.variance('ao').mean()):.4f})")
        if "ssdo" in info.methods:
            ind = groundtruth.get_reference(L, "indirect1", spp=a.spp, cache_dir=cache)
            o = out.outputs["indirect_diffuse"]
            for lay in ("indirect1.diffuse", "indirect1.diffuse.visible.near"):
                g = ind.layer(lay)
                line += (f" | SSDO vs {lay[10:]}: rmse {metrics.rmse(g, o):.4f} relMSE "
                         f"{metrics.relmse(g, o):.4f} mean {o.mean():.4f}/{g.mean():.4f} "
                         f"(floor {np.sqrt(ind.variance(lay).mean()):.4f})")
            if name == "cornell":
                inv = np.linalg.inv(rr.camera.view_matrix())
                w = rr.frame().read("position")[..., :3] @ inv[:3, :3].T + inv[:3, 3]
                floor = (rr.frame().read("normal")[..., 3] > 0.5) & (np.abs(w[..., 1]) < 1e-3) & (w[..., 0] > 0.75)
                line += (f"\n    floor by the green wall: SSDO rgb {np.round(o[floor].mean(0), 4)}"
                         f" GT rgb {np.round(ind.layer('indirect1.diffuse')[floor].mean(0), 4)}")
        print(line)
    t = a.timing_res
    print(f"\n# per-pass timings at {t}x{t} (median of 5 after 2 warm-ups, ms wall / gpu query)")
    for name, method in (("cornell", "all"), ("far-wall", "all"), ("glossy-ramp", "direct"),
                         ("furnace", "all")):
        L = scenes.load(name, resolution=(t, t))
        r = Renderer(L.data).render(method, repeats=5, warmup=2)
        print(f"{name} {method}: " + ", ".join(
            f"{p} {v['wall_ms']:.1f}/{v['gpu_ms'] if v['gpu_ms'] is None else round(v['gpu_ms'], 1)}"
            for p, v in r.timings.items()))
    print(r.gl_info)


if __name__ == "__main__":
    main()
