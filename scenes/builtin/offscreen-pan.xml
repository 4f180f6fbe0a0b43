<!-- A red sphere above a mirror floor; the camera tilts down (series 'pan', degrees) until the
     sphere leaves the top of the frame while its reflection stays in view: the reflection then
     needs pixels that screen space no longer has. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="pan" value="10"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="40"/>
        <transform name="to_world">
            <lookat origin="0, 1.2, 4" target="0, 1.2, 0" up="0, 1, 0"/>
            <!-- tilt down about the camera's own position -->
            <translate y="-1.2" z="-4"/><rotate x="1" angle="-$pan"/><translate y="1.2" z="4"/>
        </transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="mirror">
        <transform name="to_world"><scale x="5" y="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="conductor"/>
    </shape>
    <shape type="sphere" id="red_sphere">
        <point name="center" x="0" y="1.5" z="0"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.1, 0.08"/></bsdf>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="5" y="2.5"/><translate y="2.5" z="-3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.5, 0.55, 0.6"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="1" y="1.2" z="2.5"/>
        <rgb name="intensity" value="8"/>
    </emitter>
    <!-- Below the sphere: lights its underside, which is what the mirror shows. -->
    <emitter type="point">
        <point name="position" x="0" y="0.4" z="1.2"/>
        <rgb name="intensity" value="3"/>
    </emitter>
</scene>
