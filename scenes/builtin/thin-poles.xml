<!-- Thin poles (width 'pole_width', series) in front of a mirror wall. Reflected rays pass
     behind the poles in depth: a tracer that treats every depth sample as infinitely thick
     reports hits on poles the true reflection misses. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="pole_width" value="0.03"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="40"/>
        <transform name="to_world"><lookat origin="1.8, 1.2, 3.2" target="-0.3, 0.9, -1.5" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="mirror_wall">
        <transform name="to_world"><scale x="3" y="1.5"/><translate y="1.5" z="-2"/></transform>
        <bsdf type="conductor"/>
    </shape>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="4" y="4"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <bsdf type="diffuse" id="pole"><rgb name="reflectance" value="0.9, 0.5, 0.1"/></bsdf>
    <shape type="cube" id="pole_a">
        <transform name="to_world"><scale x="$pole_width" y="1" z="$pole_width"/><translate x="-1" y="1" z="-1"/></transform>
        <ref id="pole"/>
    </shape>
    <shape type="cube" id="pole_b">
        <transform name="to_world"><scale x="$pole_width" y="1" z="$pole_width"/><translate x="-0.3" y="1" z="-1.2"/></transform>
        <ref id="pole"/>
    </shape>
    <shape type="cube" id="pole_c">
        <transform name="to_world"><scale x="$pole_width" y="1" z="$pole_width"/><translate x="0.4" y="1" z="-1.4"/></transform>
        <ref id="pole"/>
    </shape>
    <shape type="sphere" id="blue_ball">
        <point name="center" x="-0.2" y="0.4" z="0.2"/>
        <float name="radius" value="0.4"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.1, 0.25, 0.8"/></bsdf>
    </shape>

    <emitter type="point">
        <point name="position" x="0.8" y="2.6" z="1.5"/>
        <rgb name="intensity" value="10"/>
    </emitter>
</scene>
