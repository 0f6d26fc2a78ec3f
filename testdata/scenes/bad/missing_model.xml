<Scene>
	<!-- The model does not exist (the embedded character, with a model). -->
	<Character scale="1"
	           model="no/such/model.fbx"/>
</Scene>
