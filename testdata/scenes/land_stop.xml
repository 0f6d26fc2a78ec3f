<?xml version="1.0" encoding="UTF-8"?>
<!-- Walk off a 0.9 m ledge, stop soon after the landing, jump on the spot
     and stand: planted feet hold through the landing's crouch and step
     into the stand pose rather than slide there. -->
<Scene unit="1" up="y">
	<Character position="0 0.9 0"/>
	<Static>
		<Plane name="ground" normal="0 1 0"/>
		<Box name="ledge" position="0 0.45 0" size="2 0.9 3"/>
	</Static>
	<Script>
		<Walk to="0 0 3.6" speed="1.3"/>
		<Stop/>
		<Wait seconds="0.6"/>
		<Jump/>
		<Wait seconds="1.5"/>
	</Script>
	<Features>
		<Landing scale="0.17"/>
	</Features>
</Scene>
