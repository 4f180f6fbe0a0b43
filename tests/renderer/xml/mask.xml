<!-- Test scene (not built in): Mitsuba's mask, a binary opacity bitmap (nearest filtered;
     textures/ beside a copy of this file, written by tests/renderer/test_real_materials.py)
     on a standing panel seen against the empty background, in front of a lit floor that ends
     at the panel (so no hole shows a surface: Mitsuba's direct component, path with
     max_depth 2, spends its second vertex on the null interaction and leaves one unlit). -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 1.4, 4" target="0, 0.8, 0" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2.5" y="1.5"/><rotate x="1" angle="-90"/><translate z="1.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <shape type="rectangle" id="panel">
        <transform name="to_world"><scale x="1.2" y="0.8"/><translate y="0.9"/></transform>
        <bsdf type="mask">
            <texture type="bitmap" name="opacity"><string name="filename" value="textures/leaf.exr"/>
                <boolean name="raw" value="true"/><string name="filter_type" value="nearest"/></texture>
            <bsdf type="principled"><rgb name="base_color" value="0.3, 0.6, 0.2"/><float name="roughness" value="0.5"/></bsdf>
        </bsdf>
    </shape>
    <emitter type="point">
        <point name="position" x="0.5" y="3" z="3"/>
        <rgb name="intensity" value="15"/>
    </emitter>
</scene>
