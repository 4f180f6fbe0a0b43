<!-- A nearly smooth metal floor with a bumpy normal map in front of coloured objects: the
     reflection direction changes per pixel, so SSR must use the mapped normal, not the
     geometric one. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.5, 4" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="3" y="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="normalmap">
            <texture type="bitmap" name="normalmap">
                <string name="filename" value="textures/bumps_normal.exr"/>
                <boolean name="raw" value="true"/>
            </texture>
            <bsdf type="roughconductor">
                <string name="distribution" value="ggx"/>
                <float name="alpha" value="0.05"/>
            </bsdf>
        </bsdf>
    </shape>
    <shape type="cube" id="green_box">
        <transform name="to_world"><scale value="0.4"/><rotate y="1" angle="25"/><translate x="-0.9" y="0.4" z="-0.8"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.7, 0.2"/></bsdf>
    </shape>
    <shape type="sphere" id="red_sphere">
        <point name="center" x="0.8" y="0.5" z="-0.6"/>
        <float name="radius" value="0.5"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.15, 0.1"/></bsdf>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="3" y="1.5"/><translate y="1.5" z="-2"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="0" y="2.8" z="1.5"/>
        <rgb name="intensity" value="10"/>
    </emitter>
</scene>
