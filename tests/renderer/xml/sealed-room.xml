<!-- Test scene (not built in): a sealed room, walls, floor and ceiling 15 cm thick slabs that
     meet at every edge, under a uniform environment. No light reaches inside: the direct light
     there is exactly zero, so whatever the renderer shows is a shadow-map leak (junctions, thin
     walls). tests/renderer/test_environment_shadows.py. -->
<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="80"/>
        <float name="near_clip" value="0.05"/>
        <float name="far_clip" value="50"/>
        <transform name="to_world"><lookat origin="1.2, 1.2, 1.2" target="-2, 1.6, -2" up="0, 1, 0"/></transform>
        <film type="hdrfilm">
            <integer name="width" value="96"/><integer name="height" value="64"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.8"/></bsdf>
    <!-- the room's inside: x, z in [-2, 2], y in [0, 2.7]; each slab overlaps its neighbours -->
    <shape type="cube" id="floor_slab"><ref id="white"/>
        <transform name="to_world"><scale x="2.15" y="0.075" z="2.15"/><translate y="-0.075"/></transform></shape>
    <shape type="cube" id="ceiling_slab"><ref id="white"/>
        <transform name="to_world"><scale x="2.15" y="0.075" z="2.15"/><translate y="2.775"/></transform></shape>
    <shape type="cube" id="wall_west"><ref id="white"/>
        <transform name="to_world"><scale x="0.075" y="1.5" z="2.15"/><translate x="-2.075" y="1.35"/></transform></shape>
    <shape type="cube" id="wall_east"><ref id="white"/>
        <transform name="to_world"><scale x="0.075" y="1.5" z="2.15"/><translate x="2.075" y="1.35"/></transform></shape>
    <shape type="cube" id="wall_north"><ref id="white"/>
        <transform name="to_world"><scale x="2.15" y="1.5" z="0.075"/><translate y="1.35" z="-2.075"/></transform></shape>
    <shape type="cube" id="wall_south"><ref id="white"/>
        <transform name="to_world"><scale x="2.15" y="1.5" z="0.075"/><translate y="1.35" z="2.075"/></transform></shape>
    <emitter type="constant"><rgb name="radiance" value="1.0"/></emitter>
</scene>
