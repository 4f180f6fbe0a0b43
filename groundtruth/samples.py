"""Sample counts of the references by default: per component, and the passes they are split
into (the variance estimate needs two or more). Here rather than in :mod:`groundtruth.render`
so that the sample plan (:mod:`groundtruth.spp_plan`), which render reads, can check its own
entries against them."""
from __future__ import annotations

#: Samples per pixel by default, per component, measured on the 2-core development machine
#: (llvm_ad_rgb) at 256x256. Render times: full 512 spp 3-8 s, direct 256 spp 1-2 s, ao 256
#: spp 0.5-1.4 s, indirect1 1024 spp 7-17 s (cornell slowest), so 2048 spp is 15-35 s; the
#: library's 128x128 films take a quarter of that. Median per-pixel relative standard error of
#: the mean on lit pixels: full ~3-8 %, direct <= 5 %, ao <= 2.3 % (a Bernoulli per sample:
#: the standard error is at most 0.5/sqrt(256) = 0.031), indirect1 ~2-3 % on mirror-floor and
#: ~9-12 % on cornell and glossy-ramp at 2048 spp (a point light near the ceiling makes the
#: one-bounce integrand heavy-tailed: halving that needs 4x the samples). Cached, so the cost
#: is paid once.
DEFAULT_SPP = {"full": 512, "direct": 256, "ao": 256, "indirect1": 2048, "env": 256}
DEFAULT_PASSES = 8
