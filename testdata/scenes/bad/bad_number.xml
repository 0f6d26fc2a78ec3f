<Scene>
	<Character/>
	<Script>
		<Wait seconds="-1"/>
	</Script>
</Scene>
