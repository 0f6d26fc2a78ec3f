<Scene>
	<Character/>
	<Script>
		<Play action="moonwalk"/>
	</Script>
</Scene>
