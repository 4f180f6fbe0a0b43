<!-- A perfect mirror floor with three objects: a red sphere cut by the frame's right edge (its
     reflection needs pixels that are off-screen), a blue box hovering above the floor (the floor
     mirrors its underside, which the camera never sees) and a yellow sphere fully in view. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.6, 4.5" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="mirror">
        <transform name="to_world"><scale x="4" y="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="conductor"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="4" y="2"/><translate y="2" z="-4"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="sphere" id="offscreen_sphere">
        <point name="center" x="2.55" y="0.6" z="0.2"/>
        <float name="radius" value="0.6"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.1, 0.08"/></bsdf>
    </shape>
    <shape type="cube" id="hovering_box">
        <transform name="to_world"><scale value="0.35"/><rotate y="1" angle="30"/><translate x="-0.9" y="0.9" z="0.3"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.8"/></bsdf>
    </shape>
    <shape type="sphere" id="yellow_sphere">
        <point name="center" x="0.3" y="0.45" z="-0.8"/>
        <float name="radius" value="0.45"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.85, 0.7, 0.1"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="0.5" y="3.2" z="2"/>
        <rgb name="intensity" value="12"/>
    </emitter>
    <!-- Low and in front, so the hovering box's underside is lit (a mirror cannot relay a delta
         light to it). -->
    <emitter type="point">
        <point name="position" x="-0.4" y="0.25" z="1.6"/>
        <rgb name="intensity" value="1.5"/>
    </emitter>
</scene>
