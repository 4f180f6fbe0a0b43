<!-- A red box on a grey floor, both rough plastic (GGX alpha 0.3 by default), the box's front
     face lit by a spot. Both of the floor's lobes carry its bounce light: the diffuse base a
     red bleed in front of the box (SSDO), the glossy coat a blurred red reflection of the lit
     face (SSR); the box in turn receives the floor's light through both of its own lobes.
     Rough plastic's sample weight mixes the lobes, so a lobe split by the sampled lobe goes
     wrong here (issue 13); the box's coat makes the sender view-dependent. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <default name="alpha" value="0.3"/>

    <integrator type="path"><integer name="max_depth" value="$max_depth"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="50"/>
        <float name="near_clip" value="0.1"/>
        <float name="far_clip" value="30"/>
        <transform name="to_world"><lookat origin="0, 0.8, 3.2" target="0, 0.3, 0" up="0, 1, 0"/></transform>
        <sampler type="multijitter"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="128"/><integer name="height" value="128"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale x="3" y="3"/><rotate x="1" angle="-90"/></transform>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="$alpha"/>
            <rgb name="diffuse_reflectance" value="0.6, 0.6, 0.6"/>
        </bsdf>
    </shape>
    <shape type="cube" id="red_box">
        <!-- 1.2 wide, 0.9 high, 0.4 deep, standing on the floor, its front face at z = -0.4 -->
        <transform name="to_world"><scale x="0.6" y="0.45" z="0.2"/><translate y="0.45" z="-0.6"/></transform>
        <bsdf type="roughplastic">
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="$alpha"/>
            <rgb name="diffuse_reflectance" value="0.8, 0.08, 0.05"/>
        </bsdf>
    </shape>

    <emitter type="spot">
        <transform name="to_world"><lookat origin="0.5, 1.8, 1.6" target="0, 0.35, -0.4" up="0, 1, 0"/></transform>
        <rgb name="intensity" value="8"/>
        <float name="cutoff_angle" value="50"/>
        <float name="beam_width" value="40"/>
    </emitter>
</scene>
