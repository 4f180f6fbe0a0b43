<!-- Test scene (not built in): one sphere per BSDF plugin the rasterizer supports, on a white
     floor under a point light and a spot, for direct-light parity of every BSDF formula. -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 1.6, 4.2" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="4" y="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <shape type="sphere" id="plastic">
        <point name="center" x="-1.5" y="0.45" z="0"/><float name="radius" value="0.45"/>
        <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.7, 0.2, 0.1"/><float name="int_ior" value="1.5"/></bsdf>
    </shape>
    <shape type="sphere" id="plastic_nonlinear">
        <point name="center" x="-0.5" y="0.45" z="0.3"/><float name="radius" value="0.45"/>
        <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.2, 0.6, 0.3"/><boolean name="nonlinear" value="true"/></bsdf>
    </shape>
    <shape type="sphere" id="roughplastic">
        <point name="center" x="0.5" y="0.45" z="0.3"/><float name="radius" value="0.45"/>
        <bsdf type="roughplastic"><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/>
            <rgb name="diffuse_reflectance" value="0.1, 0.3, 0.7"/></bsdf>
    </shape>
    <shape type="sphere" id="roughconductor">
        <point name="center" x="1.5" y="0.45" z="0"/><float name="radius" value="0.45"/>
        <bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.3"/>
            <string name="material" value="Au"/></bsdf>
    </shape>
    <emitter type="point">
        <point name="position" x="0.5" y="3" z="2"/>
        <rgb name="intensity" value="12"/>
    </emitter>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="-2.5, 2.5, 1.5" target="-0.5, 0.3, 0" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="10"/>
        <float name="cutoff_angle" value="35"/>
        <float name="beam_width" value="25"/>
    </emitter>
</scene>
