<!-- Cornell box lit by one point light: colour bleeding from the red and green walls onto the
     floor and boxes; the phenomenon separating SSDO (bleeds colour) from SSAO (only darkens). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="light_y" value="1.85"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="37"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="20"/>
        <transform name="to_world"><lookat origin="0, 1, 3.9" target="0, 1, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.725, 0.71, 0.68"/></bsdf>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.63, 0.065, 0.05"/></bsdf>
    <bsdf type="diffuse" id="green"><rgb name="reflectance" value="0.14, 0.45, 0.091"/></bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><rotate x="1" angle="-90"/><translate y="0"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="ceiling">
        <transform name="to_world"><rotate x="1" angle="90"/><translate y="2"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back">
        <transform name="to_world"><translate y="1" z="-1"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="left">
        <transform name="to_world"><rotate y="1" angle="90"/><translate x="-1" y="1"/></transform>
        <ref id="red"/>
    </shape>
    <shape type="rectangle" id="right">
        <transform name="to_world"><rotate y="1" angle="-90"/><translate x="1" y="1"/></transform>
        <ref id="green"/>
    </shape>
    <shape type="cube" id="short_box">
        <transform name="to_world">
            <scale x="0.3" y="0.3" z="0.3"/><rotate y="1" angle="-17"/><translate x="0.35" y="0.3" z="0.35"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="tall_box">
        <transform name="to_world">
            <scale x="0.3" y="0.6" z="0.3"/><rotate y="1" angle="17"/><translate x="-0.35" y="0.6" z="-0.3"/>
        </transform>
        <ref id="white"/>
    </shape>

    <emitter type="point">
        <point name="position" x="0" y="$light_y" z="0.2"/>
        <rgb name="intensity" value="3.0"/>
    </emitter>
</scene>
