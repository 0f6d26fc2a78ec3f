<?xml version="1.0"?>
<!-- The reference character speeds up toward a beam 0.5 units deep that
     hangs lower than its head: the duck must come in ahead of the beam and
     stay until it is past (probes along the look-ahead closer together than
     the beam is deep), without letting go just before it. -->
<Scene unit="1" up="y" step_rate="60">
  <Character config="../../../shared/testdata/thesis/animations/protagonist"
             up="z" scale="0.05" position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" position="0 0 0" normal="0 1 0"/>
    <Box name="beam" position="0 2.5 6" size="4 0.3 0.5"/>
  </Static>
  <Script>
    <Walk to="0 0 10"/>
    <Run to="0 0 20"/>
    <Stop/>
  </Script>
</Scene>
