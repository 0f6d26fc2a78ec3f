<?xml version="1.0"?>
<!-- The embedded character walks along a wall 100 long, 0.65 from its
     path, and lays its left hand on it. Bullet's own ray and sphere tests
     against a box that size (single precision) missed it or put it 0.04
     too far; static boxes are met exactly. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="wall" position="0.7 1 5" size="0.1 2 100"/>
  </Static>
  <Script><Walk to="0 0 8" speed="1.3"/></Script>
</Scene>
