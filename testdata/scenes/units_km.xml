<?xml version="1.0"?>
<!-- units_m.xml in kilometres: every length and speed over 1000, the
     character scaled to stand as tall (the same 1.825 m). -->
<Scene unit="1000" up="y">
  <Character position="0 0 0" scale="0.001"/>
  <Static>
    <Plane name="floor"/>
    <Box name="beam" position="0 0.00165 0.0025" size="0.003 0.0003 0.0004"/>
    <Box name="wall" position="0.0006 0.0012 0.0045" size="0.0001 0.0024 0.002"/>
    <Box name="step" position="0 0.000075 0.0075" size="0.003 0.00015 0.003"/>
  </Static>
  <Script>
    <Walk to="0 0 0.0066" speed="0.0012"/>
    <Walk to="0 0 0.008" speed="0.0012"/>
    <Jump/>
    <Wait seconds="0.5"/>
  </Script>
</Scene>
