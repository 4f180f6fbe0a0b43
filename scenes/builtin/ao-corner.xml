<!-- Two perpendicular planes, floor y = 0 and wall z = 0, much larger than the AO radius r.
     A floor point at distance h from the wall is occluded exactly for the cosine-weighted
     directions that reach the wall within r: AO(h) = 1 - (acos(a) - a sqrt(1 - a^2)) / pi with
     a = min(h / r, 1). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="50"/>
        <transform name="to_world"><lookat origin="0, 1.6, 3" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <!-- z in [0, 20]: the floor starts at the wall -->
        <transform name="to_world"><scale x="10" y="10"/><rotate x="1" angle="-90"/><translate z="10"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>
    <shape type="rectangle" id="wall">
        <transform name="to_world"><scale x="10" y="10"/><translate y="10"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.7"/></bsdf>
    </shape>

    <emitter type="directional">
        <vector name="direction" x="0.2" y="-0.8" z="-0.55"/>
        <rgb name="irradiance" value="2"/>
    </emitter>
</scene>
