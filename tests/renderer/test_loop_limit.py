"""llvmpipe's loop limit (renderer/loop_limit.py): Mesa ends every loop of a shader invocation
after 65,535 iterations in all and the shader goes on with partial sums. A render that reaches
it fails, naming the limit; one below it is as before."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from renderer import loop_limit
from renderer.errors import RendererError
from renderer.pipeline import render
from tests.helpers import REPO, assert_bad_input, run_ssgi

USER_METHOD = REPO / "tests" / "reports" / "user_method"


def _llvmpipe() -> bool:
    from renderer.context import info

    return "llvmpipe" in (info().get("GL_RENDERER") or "")


#: A GPU's driver has no such limit: there these renders succeed.
pytestmark = pytest.mark.skipif(not _llvmpipe(), reason="llvmpipe's loop limit only")


def test_a_built_in_pass_that_reaches_the_limit_fails(ctx, loaded):
    """ssr-linear at 1,024 rays on glossy-ramp at 64x64: its reflection's mean was 8.6 % low
    (0.0284 against 0.0310 at 256 rays and from the Hi-Z walk at 1,024), with no error."""
    scene = loaded("glossy-ramp", 64).data
    with pytest.raises(RendererError, match=r"render ssr-linear: \d+ shader invocations reached "
                                            r"llvmpipe's 65,535 loop iterations"):
        render(scene, "ssr-linear", {"rays": 1024}, lighting=False)
    walk = render(scene, "ssr-hiz", {"rays": 1024}, lighting=False)  # fewer steps a ray
    march = render(scene, "ssr-linear", {"rays": 256}, lighting=False)
    assert loop_limit.hits(ctx) == 0
    for r in (walk, march):
        assert abs(float(np.mean(r.outputs["specular_indirect"])) - 0.0310) < 0.0005


def test_a_user_method_that_reaches_the_limit_fails_through_the_product(tmp_path):
    """A user's AO raised to 10,000 samples (8 steps each) had read a mean bias of -0.43, against
    -0.12 at 1,000, and its time had stopped growing: the loops were cut."""
    folder = tmp_path / "huge-ao"
    shutil.copytree(USER_METHOD, folder)
    spec = folder / "method.toml"
    spec.write_text(spec.read_text().replace('name = "my-ao"', 'name = "huge-ao"')
                    .replace("max = 64", "max = 100000"))
    args = ("compare", "ao-corner", "--method", str(folder), "--res", "16", "--spp", "8")
    assert run_ssgi(*args, "--set", "samples=1000", "--out", str(tmp_path / "ok")).code == 0
    # settings this driver cannot run, as a film beyond its texture size: one line, exit 2
    assert_bad_input(run_ssgi(*args, "--set", "samples=10000", "--out", str(tmp_path / "cut")),
                     "render huge-ao: ", "reached llvmpipe's 65,535 loop iterations")
    assert not (tmp_path / "cut").exists()
    # one that declares the interface by hand keeps its own main(), guarded as a built-in's
    shader = folder / "ao.frag"
    interface = (REPO / "renderer" / "common" / "ssgi_method.glsl").read_text().replace(
        "SSGI_METHOD_GLSL", "MY_INTERFACE").replace("#define main ssgi_user_main\n", "")
    interface = interface.replace("#ifdef SSGI_INPUT_POSITION", "#if 1", 1).replace(
        "#ifdef SSGI_INPUT_NORMAL", "#if 1", 1)
    shader.write_text(interface + shader.read_text().replace(
        '#include "common/ssgi_method.glsl"', ""))
    assert_bad_input(run_ssgi(*args, "--set", "samples=10000", "--out", str(tmp_path / "cut")),
                     "render huge-ao: ", "reached llvmpipe's 65,535 loop iterations")
