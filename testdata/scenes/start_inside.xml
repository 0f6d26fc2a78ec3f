<!-- The character stands inside a crate at the start: an error at its
     position, not a walk inside the crate and a 1 m pop out of it. -->
<Scene>
	<Character position="0 0 0"/>
	<Static>
		<Plane/>
		<Box name="crate" position="0 1 0" size="2 2 2"/>
	</Static>
	<Script><Walk to="0 0 4" speed="1"/></Script>
</Scene>
