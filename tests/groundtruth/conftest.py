"""Shared fixtures: one session cache, the references several tests read, pixel geometry.

Every reference here is a real Mitsuba render at a small size; those that several tests read
are session-scoped so each distinct render happens once per run.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from groundtruth.reference import get_reference


#: A trihedral corner (floor y=0, walls z=0 and x=0, each the unit square) seen from outside:
#: every point of the three inner faces is inside the frame and seen by the camera, and every
#: bounce from one face lands on another, so all one-bounce light is "visible".
CORNER_XML = """<scene version="3.0.0">
    <default name="spp" value="16"/>
    <integrator type="path"><integer name="max_depth" value="3"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="20"/>
        <transform name="to_world"><lookat origin="3, 2.4, 3" target="0.4, 0.35, 0.4" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm"><integer name="width" value="40"/><integer name="height" value="40"/>
            <rfilter type="box"/></film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="-90"/><translate x="0.5" z="0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="rectangle" id="wall_z">
        <transform name="to_world"><scale value="0.5"/><translate x="0.5" y="0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.8"/></bsdf>
    </shape>
    <shape type="rectangle" id="wall_x">
        <transform name="to_world"><scale value="0.5"/><rotate y="1" angle="90"/><translate y="0.5" z="0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.85, 0.7, 0.1"/></bsdf>
    </shape>
    <emitter type="directional">
        <vector name="direction" x="-0.5" y="-1" z="-0.7"/>
        <rgb name="irradiance" value="3"/>
    </emitter>
</scene>
"""


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("gt-cache")


@pytest.fixture(scope="session")
def corner_xml(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("corner") / "corner.xml"
    path.write_text(CORNER_XML)
    return path


@pytest.fixture(scope="session")
def reference(cache_dir):
    """``reference(scene, component, **kw)``: get_reference into the session cache."""
    def get(scene, component, **kw):
        return get_reference(scene, component, cache_dir=cache_dir, **kw)
    return get
