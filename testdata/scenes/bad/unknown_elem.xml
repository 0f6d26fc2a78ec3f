<Scene>
	<Character/>
	<Static>
		<Cylinder position="0 0 0"/>
	</Static>
</Scene>
