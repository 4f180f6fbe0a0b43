"""Small helpers the test packages share: running the real ``ssgi`` CLI in a subprocess, and a
small environment-lit scene written into a folder."""
from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SSGI = [sys.executable, "-c", "from ssgi import main; main()"]


@dataclass
class CliResult:
    code: int
    stdout: str
    stderr: str

    @property
    def stderr_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]


def run_ssgi(*args: str, env: dict | None = None, timeout: float = 600, cwd=None) -> CliResult:
    full_env = dict(os.environ)
    full_env.pop("PYTEST_CURRENT_TEST", None)
    full_env.update(env or {})
    proc = subprocess.run([*SSGI, *args], capture_output=True, text=True, timeout=timeout,
                          env=full_env, cwd=cwd or REPO)
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


def assert_bad_input(result: CliResult, *fragments: str) -> None:
    """Exit code 2, exactly one line on stderr, no traceback, naming what was wrong."""
    assert result.code == 2, (result.code, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = [ln for ln in result.stderr_lines if not ln.startswith("ssgi: warning:")]
    assert len(lines) == 1, result.stderr
    for f in fragments:
        assert f in lines[0], (f, lines[0])


#: The sun of :func:`write_sky_scene`: 40 degrees from the zenith, a 4-degree disk.
SKY_SUN = (0.5566704, 0.7660444, -0.3213938)
SKY_XML = """<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 2.0, 5" target="0, 0.4, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="{res}"/><integer name="height" value="{res}"/>
      <rfilter type="box"/></film></sensor>
  <shape type="sphere"><point name="center" x="0" y="0.7" z="0"/><float name="radius" value="0.7"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.5"/></bsdf></shape>
  <shape type="cube"><transform name="to_world"><scale x="0.3" y="0.6" z="0.3"/>
    <translate x="1.3" y="0.6" z="0.4"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.6, 0.7"/></bsdf></shape>
  <shape type="rectangle"><transform name="to_world"><scale value="4"/><rotate x="1" angle="-90"/></transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf></shape>
  <emitter type="envmap"><string name="filename" value="sky.exr"/></emitter>
</scene>"""


def write_sky_scene(folder: Path, res: int = 64) -> Path:
    """A sphere and a box on the ground under a sky map with a sun (``SKY_SUN``, radiance 400
    against a sky of about 1): shadows a direct pass must get from the environment. Returns the
    scene file."""
    import numpy as np

    from scenes.assets import write_exr

    h, w = 64, 128
    y, x = np.mgrid[0:h, 0:w]
    theta, phi = (y + 0.5) / h * np.pi, (x + 0.5) / w * 2 * np.pi
    up = np.clip(np.cos(theta), 0, 1)
    img = np.stack([0.3 + 0.5 * up, 0.45 + 0.6 * up, 0.7 + 0.9 * up], -1).astype(np.float32)
    img[theta > np.pi / 2] = (0.15, 0.12, 0.1)
    d = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), -np.sin(theta) * np.cos(phi)], -1)
    img[d @ np.asarray(SKY_SUN) > np.cos(np.radians(4))] = (400, 380, 330)
    folder = Path(folder)
    write_exr(folder / "sky.exr", img)
    (folder / "scene.xml").write_text(SKY_XML.format(res=res))
    return folder / "scene.xml"


def residual_beyond_noise(rmse_few: float, n_few: int, rmse_many: float, n_many: int) -> float:
    """The error a stochastic method keeps however many samples it takes, from its RMSE at two
    sample counts: its own noise falls as 1 / n in squared error (rmse^2 = c / n + B), the rest
    (B: bias, and the reference's own noise) does not. sqrt(B), 0 when the error falls at least
    as fast as noise would."""
    b = (n_many * rmse_many ** 2 - n_few * rmse_few ** 2) / (n_many - n_few)
    return max(b, 0.0) ** 0.5
