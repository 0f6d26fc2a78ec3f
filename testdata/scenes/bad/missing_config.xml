<Scene>
	<!-- The character folder does not exist. -->
	<Character config="no/such/character"/>
</Scene>
