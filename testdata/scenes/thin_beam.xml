<?xml version="1.0"?>
<!-- The embedded character walks under a beam 0.1 deep, lower than its
     head: the ducking head leans forward, so a ray from the neck alone
     misses the beam over the head's top, and the head must clear it with
     its own thickness. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="beam" position="0 1.6 6" size="3 0.1 0.1"/>
  </Static>
  <Script><Walk to="0 0 12"/><Stop/></Script>
</Scene>
