<!-- Hard case: a mirror sphere so close to the camera (its surface 0.15 in front of the eye,
     near clip 0.05) that reflection rays run back towards the camera and cross the near
     plane; a mirror floor, lit coloured blocks to reflect. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="70"/>
        <float name="near_clip" value="0.05"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 0.6, 1" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="sphere" id="near_mirror">
        <point name="center" x="0.3" y="0.45" z="0.4"/>
        <float name="radius" value="0.45"/>
        <bsdf type="conductor"/>
    </shape>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="4" y="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="conductor"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="4" y="2"/><translate y="2" z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="cube" id="red_block">
        <transform name="to_world"><scale value="0.25"/><translate x="-0.6" y="0.25" z="-0.6"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.1, 0.08"/></bsdf>
    </shape>
    <shape type="cube" id="blue_block">
        <transform name="to_world"><scale value="0.2"/><rotate y="1" angle="30"/><translate x="0.7" y="0.2" z="-1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.8"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="-0.5" y="2.2" z="1.5"/>
        <rgb name="intensity" value="8"/>
    </emitter>
</scene>
