<!-- A large glossy floor seen at a grazing angle, near 1e-3 and far 1e3: depth precision,
     grazing reflection rays that run along the floor for hundreds of pixels. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="camera_height" value="0.25"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="60"/>
        <float name="near_clip" value="0.001"/>
        <float name="far_clip" value="1000"/>
        <transform name="to_world"><lookat origin="0, $camera_height, 0" target="0, 0.1, -10" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="200" y="200"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.08"/>
            <rgb name="specular_reflectance" value="0.9, 0.9, 0.9"/>
        </bsdf>
    </shape>
    <shape type="cube" id="near_box">
        <transform name="to_world"><scale value="0.3"/><translate x="-0.8" y="0.3" z="-4"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.2, 0.1"/></bsdf>
    </shape>
    <shape type="sphere" id="mid_sphere">
        <point name="center" x="1.2" y="0.6" z="-12"/>
        <float name="radius" value="0.6"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.6, 0.2"/></bsdf>
    </shape>
    <shape type="cube" id="far_block">
        <transform name="to_world"><scale x="6" y="3" z="1"/><translate x="0" y="3" z="-60"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.7"/></bsdf>
    </shape>

    <emitter type="directional">
        <vector name="direction" x="-0.45" y="-0.7" z="-0.55"/>
        <rgb name="irradiance" value="3"/>
    </emitter>
</scene>
