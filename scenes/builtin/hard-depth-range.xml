<!-- Hard case: near/far ratio 1e-8 (near clip 1e-4, far clip 1e4) with surfaces from 0.02 to
     5000 units away: a tiny sphere next to the eye, a box and a glossy panel at a few units, a
     wall far away; depth precision, the min-Z pyramid and view-space reconstruction all at once. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="60"/>
        <float name="near_clip" value="0.0001"/>
        <float name="far_clip" value="10000"/>
        <transform name="to_world"><lookat origin="0, 1, 3" target="0, 0.5, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="sphere" id="eye_sphere">
        <point name="center" x="-0.006" y="0.996" z="2.98"/>
        <float name="radius" value="0.002"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.9, 0.8, 0.2"/></bsdf>
    </shape>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="2000" y="2000"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.6, 0.6"/></bsdf>
    </shape>
    <shape type="rectangle" id="glossy_panel">
        <transform name="to_world"><scale x="1.2" y="0.8"/><rotate x="1" angle="-90"/><translate x="0.6" y="0.01" z="0.4"/></transform>
        <bsdf type="roughconductor">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.05"/>
            <rgb name="specular_reflectance" value="0.9, 0.9, 0.9"/>
        </bsdf>
    </shape>
    <shape type="cube" id="box">
        <transform name="to_world"><scale value="0.4"/><rotate y="1" angle="25"/><translate x="-0.5" y="0.4" z="-0.5"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.4, 0.8"/></bsdf>
    </shape>
    <shape type="rectangle" id="far_wall">
        <transform name="to_world"><scale x="3000" y="1500"/><translate y="1500" z="-5000"/></transform>
        <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.5, 0.4"/></bsdf>
    </shape>

    <emitter type="directional">
        <vector name="direction" x="-0.4" y="-0.8" z="-0.45"/>
        <rgb name="irradiance" value="3"/>
    </emitter>
</scene>
