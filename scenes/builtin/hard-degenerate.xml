<!-- Hard case: a mesh with degenerate and zero-area triangles (meshes/degenerate.obj: a
     repeated vertex, collinear vertices, a sliver, a vertex used only by zero-area faces) on a
     glossy floor. Nothing may turn into NaN: no zero normal normalised, no 0/0 area. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0.4, 1.4, 3" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="3" y="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.1"/>
            <rgb name="specular_reflectance" value="0.8, 0.8, 0.8"/>
        </bsdf>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="3" y="1.5"/><translate y="1.5" z="-1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <shape type="obj" id="pyramid">
        <string name="filename" value="meshes/degenerate.obj"/>
        <transform name="to_world"><rotate y="1" angle="20"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.8, 0.3, 0.1"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="1" y="2.5" z="1.5"/>
        <rgb name="intensity" value="8"/>
    </emitter>
</scene>
