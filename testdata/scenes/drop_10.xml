<?xml version="1.0" encoding="UTF-8"?>
<!-- Walk off a 1.0 m ledge: landing tests compare three heights. -->
<Scene unit="1" up="y">
	<Character position="0 1.0 0"/>
	<Static>
		<Plane name="ground" normal="0 1 0"/>
		<Box name="ledge" position="0 0.5 0" size="3 1.0 4"/>
	</Static>
	<Script>
		<Walk to="0 0 4" speed="1.2"/>
		<Stop/>
		<Wait seconds="0.8"/>
	</Script>
	<Features>
		<Landing scale="0.17"/>
		<Skirt radius="0.03" half_height="0.1"/>
	</Features>
</Scene>
