<?xml version="1.0"?>
<!-- The embedded character stands for two seconds beside a wall 1.4 m to
     its left, inside the circle the orbit camera goes round it on (2.7 m
     from its middle): for a third of the turn the orbit's eye was behind
     the wall, and the frame showed nothing but the wall. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="wall" position="1.5 1.5 0" size="0.2 3 8"/>
  </Static>
  <Script><Wait seconds="2"/></Script>
</Scene>
