<?xml version="1.0" encoding="UTF-8"?>
<!-- The reference character in the reference level, placed as the reference
     engine placed them (world units, Y up): protagonist scale 0.05,
     testRoomLedge at the origin scale 0.5, the obstacle at (8,0,0) turned 180
     degrees and scaled (0.4,0.45,0.75), the polls at (30,3,10) turned 180 and
     scaled 1.2. The character walks +X under the obstacle's beam, then past
     the polls on its right. Paths are relative to this file: the shared test
     data sits beside the project. -->
<Scene unit="1" up="y" gravity="0 -9.8 0" step_rate="60">
	<Character config="../../../shared/testdata/thesis/animations/protagonist"
	           model="../../../shared/testdata/thesis/models/protagonist.fbx"
	           scale="0.05" up="z" position="0 -0.1 0" heading="90"/>
	<Static>
		<Mesh name="level" path="../../../shared/testdata/thesis/models/testRoomLedge.obj" scale="0.5"/>
		<Mesh name="obstacle" path="../../../shared/testdata/thesis/models/obstacle.obj"
		      position="8 0 0" rotation="0 180 0" scale="0.4 0.45 0.75"/>
		<Mesh name="polls" path="../../../shared/testdata/thesis/models/polls.obj"
		      position="30 3 10" rotation="0 180 0" scale="1.2"/>
	</Static>
	<Script>
		<Walk to="16 0 0" speed="4"/>
		<Walk to="26 0 -1.5" speed="4"/>
		<Walk to="34 0 -2" speed="4"/>
		<Stop/>
		<Wait seconds="0.5"/>
	</Script>
</Scene>
