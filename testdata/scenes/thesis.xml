<?xml version="1.0" encoding="UTF-8"?>
<!-- The reference character in the reference level, placed as the reference
     engine placed them (world units, Y up): protagonist scale 0.05,
     testRoomLedge at the origin scale 0.5, the obstacle at (8,0,0) turned 180
     degrees and scaled (0.4,0.45,0.75), the polls at (30,3,10) turned 180 and
     scaled 1.2. The obstacle is a low platform under a wavy roof that is
     lowest (2.7 above the platform) near z = 0 and rises toward z = 7: the
     character starts on the platform, walks +X under the low part, ducking,
     then turns and walks +Z to where the roof is high, standing up again.
     Paths are relative to this file: the shared test data sits beside the
     project. -->
<Scene unit="1" up="y" gravity="0 -9.8 0" step_rate="60">
	<Character config="../../../shared/testdata/thesis/animations/protagonist"
	           model="../../../shared/testdata/thesis/models/protagonist.fbx"
	           scale="0.05" up="z" position="5.3 0.16 0" heading="90"/>
	<Static>
		<Mesh name="level" path="../../../shared/testdata/thesis/models/testRoomLedge.obj" scale="0.5"/>
		<Mesh name="obstacle" path="../../../shared/testdata/thesis/models/obstacle.obj"
		      position="8 0 0" rotation="0 180 0" scale="0.4 0.45 0.75"/>
		<Mesh name="polls" path="../../../shared/testdata/thesis/models/polls.obj"
		      position="30 3 10" rotation="0 180 0" scale="1.2"/>
	</Static>
	<Script>
		<Walk to="8.2 0 0" speed="3"/>
		<Walk to="8.2 0 8" speed="3"/>
		<Stop/>
		<Wait seconds="0.5"/>
	</Script>
</Scene>
