<Scene>
	<Character/>
	<Static>
</Scene>
