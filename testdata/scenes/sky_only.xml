<?xml version="1.0" encoding="UTF-8"?>
<!-- Nothing in view but the character: the scene's one plane (which replaces
     the automatic ground) lies so far below that it is never drawn, so every
     other pixel is sky (no depth). Render tests take the character's
     silhouette from the depth AOV. -->
<Scene unit="1" up="y">
	<Character config=""/>
	<Static>
		<Plane name="far_below" position="0 -100000 0" normal="0 1 0"/>
	</Static>
</Scene>
