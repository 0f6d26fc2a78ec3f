<Scene>
	<Character/>
	<Features><Landing scale="0.1"/></Features>
	<Features><Landing scale="0.2"/></Features>
	<Script><Wait seconds="0.1"/></Script>
	<Script><Wait seconds="5"/></Script>
</Scene>
