<?xml version="1.0"?>
<!-- The embedded character walks onto a 0.15 step (0.08 of its height):
     higher than its capsule's round bottom can stand on by the step's edge
     alone, lower than the controller's step height. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="step" position="0 0.075 5" size="3 0.15 4"/>
  </Static>
  <Script><Walk to="0 0 6"/><Stop/></Script>
</Scene>
