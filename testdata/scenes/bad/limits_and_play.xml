<Scene>
	<!-- A character folder whose limits.cfg has three errors, and a <Play>
	     of an action it lacks: the folder's errors come first. -->
	<Character config="../../config/limits/broken"/>
	<Static>
		<Plane normal="0 1 0"/>
	</Static>
	<Script>
		<Play action="moonwalk"/>
	</Script>
</Scene>
