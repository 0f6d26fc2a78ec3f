<?xml version="1.0"?>
<!-- The embedded character walks 7 m down a corridor 1.2 m wide: a wall on
     its left from z = 1 to 6, one on its right from z = 2.5 to 5.5. The
     orbit camera circles the middle of the whole walk about 11 m out, so for
     most of the turn a wall stands between that circle and the character:
     the eye must come in front of it, toward the character. (Swept from the
     middle of the walk instead, the eye saw nothing but wall for long
     stretches, or sat inside one.) -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="left" position="0.6 1.2 3.5" size="0.1 2.4 5"/>
    <Box name="right" position="-0.7 1.2 4" size="0.1 2.4 3"/>
  </Static>
  <Script><Walk to="0 0 7" speed="1.0"/><Stop/></Script>
</Scene>
