<Scene up="y">
	<Script><Wait seconds="1"/></Script>
</Scene>
