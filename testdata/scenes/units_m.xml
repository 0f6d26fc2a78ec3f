<?xml version="1.0"?>
<!-- One walk in metres: under a beam (a duck), past a wall on the left
     (a touch), onto a 0.15 step (0.08 of the character's height) and a
     jump on it. units_cm.xml and units_km.xml are the same scene in
     centimetres and in kilometres: each bakes the same motion. -->
<Scene unit="1" up="y">
  <Character position="0 0 0" scale="1"/>
  <Static>
    <Plane name="floor"/>
    <Box name="beam" position="0 1.65 2.5" size="3 0.3 0.4"/>
    <Box name="wall" position="0.6 1.2 4.5" size="0.1 2.4 2"/>
    <Box name="step" position="0 0.075 7.5" size="3 0.15 3"/>
  </Static>
  <Script>
    <Walk to="0 0 6.6" speed="1.2"/>
    <Walk to="0 0 8" speed="1.2"/>
    <Jump/>
    <Wait seconds="0.5"/>
  </Script>
</Scene>
