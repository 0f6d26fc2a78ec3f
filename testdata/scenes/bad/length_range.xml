<?xml version="1.0"?>
<!-- Lengths the physics cannot hold: a skirt capsule's radius under 0.1 mm,
     a touch sphere's past 1e6 m and a swing lift past 1e6 m, each an error
     at its attribute (they failed as "physics:" messages without a place). -->
<Scene>
  <Character/>
  <Static><Plane/></Static>
  <Script><Walk to="0 0 2"/></Script>
  <Features>
    <Skirt radius="1e-9"/>
    <Touch radius="1e9"/>
    <Feet swing_lift="2e6"/>
  </Features>
</Scene>
