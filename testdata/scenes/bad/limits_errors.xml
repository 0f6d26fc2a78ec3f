<Scene>
	<!-- A character folder whose bones.cfg and limits.cfg both have an
	     error: the character does not load, and limits.cfg is still read
	     for its own errors. -->
	<Character config="../../config/limits/bones_error"/>
	<Static>
		<Plane normal="0 1 0"/>
	</Static>
</Scene>
