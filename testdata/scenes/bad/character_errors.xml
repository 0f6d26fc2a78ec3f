<Scene>
	<!-- A character folder with errors in two files, and an error of the
	     scene's own. -->
	<Character config="../../config/chars/many_files"/>
	<Static>
		<Plane normal="0 0 0"/>
	</Static>
</Scene>
