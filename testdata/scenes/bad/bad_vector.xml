<Scene>
	<Character position="0 abc 0"/>
</Scene>
