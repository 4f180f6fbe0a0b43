<!-- A white box and a green wall at distance d (series): the green bounce onto the floor and the
     box's facing side falls off with d; beyond a screen-space method's radius it is far-field
     light that the method cannot gather. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="d" value="0.5"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="55"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="1.8, 1.6, 4.2" target="-0.6, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="5" y="5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="cube" id="box">
        <!-- occupies x in [0, 1], y in [0, 1], z in [-0.5, 0.5]: its -x face is at x = 0 -->
        <transform name="to_world"><scale value="0.5"/><translate x="0.5" y="0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.75, 0.75, 0.75"/></bsdf>
    </shape>
    <shape type="rectangle" id="green_wall">
        <!-- plane x = -d facing +x, 3 wide and 2 high -->
        <transform name="to_world">
            <scale x="1.5" y="1"/><rotate y="1" angle="90"/><translate x="-$d" y="1"/>
        </transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.7, 0.1"/></bsdf>
    </shape>

    <emitter type="directional">
        <vector name="direction" x="-0.75" y="-0.6" z="-0.25"/>
        <rgb name="irradiance" value="2.5"/>
    </emitter>
</scene>
