<!-- The lecture's example: a blue and a yellow wall meeting at a corner. Each wall receives
     light bounced from the other: yellow on the blue wall, blue on the yellow wall, strongest
     near the corner line. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="20"/>
        <transform name="to_world"><lookat origin="2.4, 1.3, 2.4" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="blue_wall">
        <!-- plane z = 0, x in [0, 2], facing +z -->
        <transform name="to_world"><translate x="1" y="1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.05, 0.12, 0.8"/></bsdf>
    </shape>
    <shape type="rectangle" id="yellow_wall">
        <!-- plane x = 0, z in [0, 2], facing +x -->
        <transform name="to_world"><rotate y="1" angle="90"/><translate y="1" z="1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.85, 0.7, 0.05"/></bsdf>
    </shape>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><rotate x="1" angle="-90"/><translate x="1" z="1"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>

    <emitter type="directional">
        <vector name="direction" x="-0.6" y="-0.7" z="-0.4"/>
        <rgb name="irradiance" value="2.5"/>
    </emitter>
</scene>
