<?xml version="1.0" encoding="UTF-8"?>
<!-- The reference character in the reference level (placement as in
     thesis.xml), second part of the reference walk: from the floor step at
     x = 19.5 it walks, runs and walks +X past the polls on its right
     (they stand from z = 0.2 on; the path keeps 0.9 units clear). -->
<Scene unit="1" up="y" gravity="0 -9.8 0" step_rate="60">
	<Character config="../../../shared/testdata/thesis/animations/protagonist"
	           model="../../../shared/testdata/thesis/models/protagonist.fbx"
	           scale="0.05" up="z" position="19.5 0.2 -0.9" heading="90"/>
	<Static>
		<Mesh name="level" path="../../../shared/testdata/thesis/models/testRoomLedge.obj" scale="0.5"/>
		<Mesh name="obstacle" path="../../../shared/testdata/thesis/models/obstacle.obj"
		      position="8 0 0" rotation="0 180 0" scale="0.4 0.45 0.75"/>
		<Mesh name="polls" path="../../../shared/testdata/thesis/models/polls.obj"
		      position="30 3 10" rotation="0 180 0" scale="1.2"/>
	</Static>
	<Script>
		<Walk to="24 0 -0.9" speed="5"/>
		<Run to="30 0 -0.9" speed="16"/>
		<Walk to="38 0 -0.9" speed="5"/>
		<Stop/>
	</Script>
</Scene>
