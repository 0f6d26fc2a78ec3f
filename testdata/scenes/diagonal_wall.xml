<?xml version="1.0"?>
<!-- A wall turned 20 degrees across the path, on the left: the left palm
     turns onto it further than the wrist's twist allows. Held at the end of
     its range it stays there; the solver's nearer end swapped as the twist
     asked for crossed a half turn, and the hand flipped 180 degrees in a
     frame while it held the wall. -->
<Scene unit="1" up="y">
  <Character/>
  <Static>
    <Plane/>
    <Box name="diagonal" position="0.9 1.2 4" size="0.1 2.4 5" rotation="0 20 0"/>
  </Static>
  <Script><Walk to="0 0 8" speed="1.1"/><Stop/></Script>
</Scene>
