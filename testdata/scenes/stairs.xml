<?xml version="1.0"?>
<!-- The embedded character climbs three 0.15 steps onto a landing. A held
     foot drawn after the body against the next riser lets go rather than
     pushing into it. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="s1" position="0 0.075 3.15" size="3 0.15 0.3"/>
    <Box name="s2" position="0 0.15 3.45" size="3 0.3 0.3"/>
    <Box name="s3" position="0 0.225 3.75" size="3 0.45 0.3"/>
    <Box name="s4" position="0 0.3 5.0" size="3 0.6 2.2"/>
  </Static>
  <Script><Walk to="0 0 5"/><Stop/></Script>
</Scene>
