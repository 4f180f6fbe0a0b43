<!-- Test scene (not built in): Mitsuba's principled BSDF, constant and textured (base_color,
     roughness, metallic from bitmaps in textures/ beside a copy of this file, which tests/renderer/test_real_materials.py
     writes), under a point light and a spot. -->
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
    <shape type="rectangle" id="textured">
        <transform name="to_world"><scale x="2.5" y="2.5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="principled">
            <texture type="bitmap" name="base_color"><string name="filename" value="textures/base.exr"/></texture>
            <texture type="bitmap" name="roughness"><string name="filename" value="textures/rough.exr"/><boolean name="raw" value="true"/></texture>
            <texture type="bitmap" name="metallic"><string name="filename" value="textures/metal.exr"/><boolean name="raw" value="true"/></texture>
            <float name="specular" value="0.6"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="dielectric_like">
        <point name="center" x="-1.2" y="0.5" z="0"/><float name="radius" value="0.5"/>
        <bsdf type="principled"><rgb name="base_color" value="0.7, 0.2, 0.1"/>
            <float name="roughness" value="0.45"/><float name="specular" value="0.5"/></bsdf>
    </shape>
    <shape type="sphere" id="metal">
        <point name="center" x="0" y="0.5" z="0.3"/><float name="radius" value="0.5"/>
        <bsdf type="principled"><rgb name="base_color" value="0.9, 0.6, 0.2"/>
            <float name="roughness" value="0.35"/><float name="metallic" value="1"/></bsdf>
    </shape>
    <shape type="sphere" id="tinted">
        <point name="center" x="1.2" y="0.5" z="0"/><float name="radius" value="0.5"/>
        <bsdf type="principled"><rgb name="base_color" value="0.2, 0.4, 0.8"/>
            <float name="roughness" value="0.6"/><float name="metallic" value="0.4"/>
            <float name="spec_tint" value="0.5"/><float name="eta" value="1.6"/></bsdf>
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
