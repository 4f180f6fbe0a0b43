<!-- Hard case: albedo exactly 0 and exactly 1, and a light 1e4 times brighter than the other.
     Pure-white floor and back wall, a black box and a white box; a dim point light over the
     scene and a narrow spot light of 1e4 times its intensity on one patch of the floor. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 1.5, 3.2" target="0, 0.4, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="1, 1, 1"/></bsdf>
    <bsdf type="diffuse" id="black"><rgb name="reflectance" value="0, 0, 0"/></bsdf>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2" y="2"/><rotate x="1" angle="-90"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="rectangle" id="back_wall">
        <transform name="to_world"><scale x="2" y="1.5"/><translate y="1.5" z="-2"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube" id="black_box">
        <transform name="to_world"><scale value="0.3"/><rotate y="1" angle="25"/><translate x="-0.5" y="0.3" z="-0.3"/></transform>
        <ref id="black"/>
    </shape>
    <shape type="cube" id="white_box">
        <transform name="to_world"><scale x="0.25" y="0.5" z="0.25"/><rotate y="1" angle="-15"/><translate x="0.6" y="0.5" z="-0.6"/></transform>
        <ref id="white"/>
    </shape>

    <emitter type="point">
        <point name="position" x="0" y="2.5" z="1"/>
        <rgb name="intensity" value="2"/>
    </emitter>
    <emitter type="spot">
        <transform name="to_world"><lookat origin="0.2, 2.5, 0.3" target="0.2, 0, 0.3" up="0, 0, 1"/></transform>
        <rgb name="intensity" value="20000"/>
        <float name="cutoff_angle" value="4"/>
        <float name="beam_width" value="3"/>
    </emitter>
</scene>
