<?xml version="1.0"?>
<!-- A short bake for the fault-injection tests: the default character walks
     half a metre past a box and stops (about a second of frames). -->
<Scene unit="1" up="y" step_rate="30">
  <Character position="0 0 0"/>
  <Static>
    <Plane name="ground"/>
    <Box name="wall" position="0.5 1 0.5" size="0.1 2 2"/>
  </Static>
  <Script>
    <Walk to="0 0 0.5" speed="1"/>
    <Wait seconds="0.2"/>
  </Script>
</Scene>
