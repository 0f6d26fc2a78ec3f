<?xml version="1.0" encoding="UTF-8"?>
<!-- The embedded default scene: one run that shows every procedural feature.
     Metres, Y up; the character starts facing +Z on a raised walkway.
     walk, speed up to a run, duck under a beam, walk along a wall touching it
     with the left hand, step off the end of the walkway, land, stop. -->
<Scene unit="1" up="y" gravity="0 -9.8 0" step_rate="60">
	<Character config="" position="0 0.6 0" heading="0"/>

	<Static>
		<Plane name="ground" position="0 0 0" normal="0 1 0" friction="0.9"/>
		<!-- The walkway: 0.6 m high, from z = -2 to z = 22. -->
		<Box name="walkway" position="0 0.3 10" size="3 0.6 24" friction="0.8"/>
		<!-- A beam across the walkway, its underside 1.45 m above it. -->
		<Box name="beam" position="0 2.2 8" size="3 0.3 0.3"/>
		<!-- A wall on the character's left, within arm's reach. -->
		<Box name="wall" position="0.62 1.6 15" size="0.1 2 6"/>
	</Static>

	<Script>
		<Walk to="0 0 3" speed="1.3"/>
		<Run to="0 0 6.2" speed="3.6"/>
		<Walk to="0 0 11" speed="1.1"/>
		<Walk to="0 0 18.5" speed="1.1"/>
		<Walk to="0 0 24.5" speed="1.3"/>
		<Stop/>
		<Wait seconds="1"/>
	</Script>

	<Features>
		<Locomotion walk_speed="1.2" run_speed="4.0" step_time="0.55" step_time_run="0.3"/>
		<!-- A 0.6 m drop lands at about 3.4 m/s: a crouch of about 0.6. -->
		<Landing scale="0.17"/>
		<!-- A short skirt: slim bodies, free enough to let the legs through. -->
		<Skirt radius="0.03" half_height="0.07"
		       x_min="-0.9" x_max="0.9" y_min="-0.4" y_max="0.4"/>
	</Features>
</Scene>
