<!-- Test scene (not built in): Mitsuba's blendbsdf, its weight a bitmap (textures/ beside a
     copy of this file, written by tests/renderer/test_real_materials.py) and a constant, under
     a point light and a spot. -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 2.2, 4.2" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2.5" y="2.5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="blendbsdf">
            <texture type="bitmap" name="weight"><string name="filename" value="textures/weight.exr"/><boolean name="raw" value="true"/></texture>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.3, 0.2"/></bsdf>
            <bsdf type="roughplastic"><string name="distribution" value="ggx"/><float name="alpha" value="0.2"/>
                <rgb name="diffuse_reflectance" value="0.8, 0.8, 0.2"/></bsdf>
        </bsdf>
    </shape>
    <shape type="sphere" id="principled_copper">
        <point name="center" x="-0.7" y="0.5" z="0.2"/><float name="radius" value="0.5"/>
        <bsdf type="blendbsdf"><float name="weight" value="0.4"/>
            <bsdf type="principled"><rgb name="base_color" value="0.2, 0.7, 0.3"/>
                <float name="roughness" value="0.5"/><float name="metallic" value="0.6"/></bsdf>
            <bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.3"/>
                <string name="material" value="Cu"/></bsdf>
        </bsdf>
    </shape>
    <shape type="sphere" id="twosided_blend">
        <point name="center" x="0.8" y="0.5" z="0"/><float name="radius" value="0.5"/>
        <bsdf type="twosided"><bsdf type="blendbsdf"><float name="weight" value="0.7"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.2, 0.8"/></bsdf>
            <bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.6, 0.6, 0.6"/></bsdf>
        </bsdf></bsdf>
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
