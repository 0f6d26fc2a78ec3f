<Scene>
	<Character/>
	<Static>
		<Box position="0 0 0" size="1 0 1"/>
	</Static>
</Scene>
