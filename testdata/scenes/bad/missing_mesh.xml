<Scene>
	<Character/>
	<Static>
		<Mesh path="no/such/level.obj"/>
	</Static>
</Scene>
