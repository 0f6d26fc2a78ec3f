<Scene>
	<!-- Two errors that do not depend on each other. -->
	<Character/>
	<Static>
		<Box position="0 0 0" size="1 1 1" friction="rough"/>
	</Static>
	<Script>
		<Walk to="1 2"/>
	</Script>
</Scene>
