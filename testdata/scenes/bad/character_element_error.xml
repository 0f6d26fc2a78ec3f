<Scene>
	<!-- <Character> itself has an error: the folder it names is not known,
	     so its errors are not reported. -->
	<Character config="../../config/chars/many_files" heading="north"/>
</Scene>
