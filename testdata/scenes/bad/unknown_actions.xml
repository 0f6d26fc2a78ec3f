<Scene>
	<!-- Two unknown actions and a box of the wrong size. -->
	<Character/>
	<Static>
		<Box position="0 0 0" size="1 -1 1"/>
	</Static>
	<Script>
		<Play action="moonwalk"/>
		<Wait seconds="1"/>
		<Play action="cartwheel"/>
	</Script>
</Scene>
