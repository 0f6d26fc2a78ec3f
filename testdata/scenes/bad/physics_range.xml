<Scene>
	<Character position="2000000 0 0"/>
	<Static>
		<Box position="0 0 0" size="3 2 0.00001"/>
		<Box position="0 0 5e6" size="1 1 1"/>
	</Static>
</Scene>
