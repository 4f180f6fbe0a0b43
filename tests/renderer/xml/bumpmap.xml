<!-- Test scene (not built in): Mitsuba's bumpmap around a diffuse floor and a principled wall
     (height bitmaps in textures/ beside a copy of this file, written by
     tests/renderer/test_real_materials.py), under a point light and a spot. -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0.3, 1.8, 4.2" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2.5" y="2.5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="bumpmap">
            <texture type="bitmap"><string name="filename" value="textures/height.exr"/><boolean name="raw" value="true"/></texture>
            <float name="scale" value="0.08"/>
            <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.55, 0.5"/></bsdf>
        </bsdf>
    </shape>
    <shape type="rectangle" id="wall">
        <transform name="to_world"><scale x="1.5" y="1"/><translate y="1" z="-1"/></transform>
        <bsdf type="bumpmap">
            <texture type="bitmap"><string name="filename" value="textures/ripples.exr"/><boolean name="raw" value="true"/>
                <transform name="to_uv"><scale x="2" y="1"/></transform></texture>
            <float name="scale" value="0.05"/>
            <bsdf type="principled"><rgb name="base_color" value="0.3, 0.5, 0.8"/>
                <float name="roughness" value="0.4"/><float name="metallic" value="0.3"/></bsdf>
        </bsdf>
    </shape>
    <emitter type="point">
        <point name="position" x="0.8" y="2.5" z="1.5"/>
        <rgb name="intensity" value="10"/>
    </emitter>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="-2.5, 2.5, 1.5" target="-0.5, 0.3, 0" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="10"/>
        <float name="cutoff_angle" value="35"/>
        <float name="beam_width" value="25"/>
    </emitter>
</scene>
