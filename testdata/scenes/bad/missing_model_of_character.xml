<Scene>
	<!-- A character folder that exists, with a model that does not. -->
	<Character config="../../config/good" model="no/such/model.glb"/>
</Scene>
