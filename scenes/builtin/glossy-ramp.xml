<!-- A metal floor whose GGX roughness ramps from nearly smooth (left) to rough (right), pillars
     standing on it (reflections sharp at the contact, blurring with distance: contact
     hardening) and tall bright strips (reflections stretched vertically: specular elongation). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="55"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="40"/>
        <transform name="to_world"><lookat origin="0, 1.2, 4" target="0, 0.6, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <!-- u runs along +x, so the ramp runs left to right across the image -->
        <transform name="to_world"><scale x="3.5" y="3.5"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <texture type="bitmap" name="alpha">
                <string name="filename" value="textures/roughness_ramp.exr"/>
                <boolean name="raw" value="true"/>
            </texture>
        </bsdf>
    </shape>
    <bsdf type="diffuse" id="pillar"><rgb name="reflectance" value="0.75, 0.3, 0.1"/></bsdf>
    <shape type="cube" id="pillar_left">
        <transform name="to_world"><scale x="0.12" y="0.6" z="0.12"/><translate x="-1.6" y="0.6" z="0"/></transform>
        <ref id="pillar"/>
    </shape>
    <shape type="cube" id="pillar_mid">
        <transform name="to_world"><scale x="0.12" y="0.6" z="0.12"/><translate x="0" y="0.6" z="0"/></transform>
        <ref id="pillar"/>
    </shape>
    <shape type="cube" id="pillar_right">
        <transform name="to_world"><scale x="0.12" y="0.6" z="0.12"/><translate x="1.6" y="0.6" z="0"/></transform>
        <ref id="pillar"/>
    </shape>
    <bsdf type="diffuse" id="strip"><rgb name="reflectance" value="0.95, 0.95, 0.95"/></bsdf>
    <shape type="rectangle" id="strip_left">
        <transform name="to_world"><scale x="0.08" y="1.2"/><translate x="-0.8" y="1.2" z="-1.5"/></transform>
        <ref id="strip"/>
    </shape>
    <shape type="rectangle" id="strip_right">
        <transform name="to_world"><scale x="0.08" y="1.2"/><translate x="0.8" y="1.2" z="-1.5"/></transform>
        <ref id="strip"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="4" y="2"/><translate y="2" z="-2.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.1, 0.12"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="0" y="2.5" z="0.5"/>
        <rgb name="intensity" value="4"/>
    </emitter>
    <!-- Floods the strips so that they are the brightest things the floor reflects. -->
    <emitter type="spot">
        <transform name="to_world"><lookat origin="0, 1.4, 0.2" target="0, 1.2, -1.5" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="30"/>
        <float name="cutoff_angle" value="60"/>
        <float name="beam_width" value="50"/>
    </emitter>
</scene>
