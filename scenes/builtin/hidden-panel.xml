<!-- A red panel on a white floor, its lit face turned from the camera (angle 0) to away from it
     (angle 180). The red bounce on the floor stays; the panel's lit face, its source, leaves the
     screen: the light that single-layer screen space loses when the source is not seen. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="angle" value="0"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 2.4, 3.6" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="4" y="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf>
    </shape>
    <shape type="rectangle" id="panel">
        <!-- 1.2 wide, 1 high, standing on the floor, its red face towards +z at angle 0 -->
        <transform name="to_world">
            <scale x="0.6" y="0.5"/><translate y="0.5"/><rotate y="1" angle="$angle"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.08, 0.05"/></bsdf>
    </shape>

    <!-- The spot turns with the panel so its red face is lit the same way at every angle. -->
    <emitter type="spot">
        <transform name="to_world">
            <lookat origin="0.3, 1.6, 1.6" target="0, 0.3, 0" up="0, 1, 0"/><rotate y="1" angle="$angle"/>
        </transform>
        <rgb name="intensity" value="6"/>
        <float name="cutoff_angle" value="50"/>
        <float name="beam_width" value="40"/>
    </emitter>
</scene>
