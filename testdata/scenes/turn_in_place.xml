<?xml version="1.0" encoding="UTF-8"?>
<!-- Turns on the spot (half a turn, a quarter back), a short walk and a
     turn as it stops: the feet step round with the body, each planted
     foot keeping its ground point and its heading while it is down. -->
<Scene unit="1" up="y">
	<Character position="0 0 0"/>
	<Static>
		<Plane name="ground" normal="0 1 0"/>
	</Static>
	<Script>
		<Wait seconds="0.5"/>
		<Turn heading="180"/>
		<Wait seconds="0.5"/>
		<Turn heading="-90"/>
		<Walk to="-2 0 0" speed="1.2"/>
		<Turn heading="90"/>
		<Wait seconds="0.5"/>
	</Script>
</Scene>
