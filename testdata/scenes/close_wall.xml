<?xml version="1.0"?>
<!-- The embedded character walks along a wall whose face is 0.27 from its
     path and lays its left hand on it: the elbow bends away from the wall
     (it was bent out through it, the upper arm 0.03 H in, for 4.9 s). -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="wall" position="0.32 1.2 4" size="0.1 2.4 6"/>
  </Static>
  <Script><Walk to="0 0 8" speed="1.2"/><Stop/></Script>
</Scene>
