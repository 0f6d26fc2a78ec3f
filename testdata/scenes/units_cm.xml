<?xml version="1.0"?>
<!-- units_m.xml in centimetres: every length and speed times 100, the
     character scaled to stand as tall (the same 1.825 m). -->
<Scene unit="0.01" up="y">
  <Character position="0 0 0" scale="100"/>
  <Static>
    <Plane name="floor"/>
    <Box name="beam" position="0 165 250" size="300 30 40"/>
    <Box name="wall" position="60 120 450" size="10 240 200"/>
    <Box name="step" position="0 7.5 750" size="300 15 300"/>
  </Static>
  <Script>
    <Walk to="0 0 660" speed="120"/>
    <Walk to="0 0 800" speed="120"/>
    <Jump/>
    <Wait seconds="0.5"/>
  </Script>
</Scene>
