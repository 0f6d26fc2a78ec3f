<Scene unit="0.01">
	<Character position="200000000 0 0" scale="100"/>
	<Static>
		<Box position="0 0 0" size="300 200 0.001"/>
		<Box position="0 0 50000000" size="100 100 100"/>
		<Box position="0 0 5e8" size="100 100 100"/>
	</Static>
</Scene>
