<?xml version="1.0"?>
<!-- The reference character and its skirt with the default limits (no
     <Features>): it walks under a beam low enough to duck deep, onto a step
     and jumps. Ducking, its thighs come up under the front of the skirt and
     push it far past its limits unless the limits hold. -->
<Scene unit="1" up="y" step_rate="60">
  <Character config="../../../shared/testdata/thesis/animations/protagonist"
             model="../../../shared/testdata/thesis/models/protagonist.fbx"
             up="z" scale="0.05" position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" position="0 0 0" normal="0 1 0"/>
    <Box name="beam" position="0 3.2 6" size="4 0.3 0.3"/>
    <Box name="step" position="0 0.05 10" size="4 0.1 2"/>
  </Static>
  <Script>
    <Walk to="0 0 12"/>
    <Play action="jump"/>
    <Stop/>
  </Script>
</Scene>
