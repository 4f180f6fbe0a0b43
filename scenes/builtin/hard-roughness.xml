<!-- Hard case: roughness at its limits. The left floor panel is a GGX conductor with alpha
     exactly 0, the right one exactly 1 by default (series: alpha 0, 0.5, 1); a roughplastic
     box with alpha 0. A GGX lobe of width 0 or a 1/alpha^2 must not turn into Inf or NaN. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="alpha" value="1"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 1.3, 3" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor_smooth">
        <transform name="to_world"><scale x="1" y="3"/><rotate x="1" angle="-90"/><translate x="-1"/></transform>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0"/>
        </bsdf>
    </shape>
    <shape type="rectangle" id="floor_rough">
        <transform name="to_world"><scale x="1" y="3"/><rotate x="1" angle="-90"/><translate x="1"/></transform>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="$alpha"/>
        </bsdf>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="2" y="1.5"/><translate y="1.5" z="-1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.3, 0.6, 0.3"/></bsdf>
    </shape>
    <shape type="cube" id="plastic_box">
        <transform name="to_world"><scale value="0.3"/><rotate y="1" angle="20"/><translate x="0" y="0.3" z="-0.5"/></transform>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0"/>
            <rgb name="diffuse_reflectance" value="0.8, 0.2, 0.1"/>
        </bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="0.3" y="2.5" z="1.5"/>
        <rgb name="intensity" value="8"/>
    </emitter>
</scene>
