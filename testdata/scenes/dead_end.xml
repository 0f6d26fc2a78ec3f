<?xml version="1.0"?>
<!-- The embedded character walks down a corridor 0.7 m wide into its dead
     end and stands there a second, facing the end wall, which stops it
     about 0.1 H short of its middle. The follow camera looks from in front,
     down the corridor, until the end comes near: there the walls left it
     no room on any side but behind, and the sphere sweep pulled the eye
     into the figure. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="left" position="0.45 1.25 2" size="0.2 2.5 6"/>
    <Box name="right" position="-0.45 1.25 2" size="0.2 2.5 6"/>
    <Box name="end" position="0 1.25 4.6" size="1.1 2.5 0.2"/>
  </Static>
  <Script><Walk to="0 0 4.5"/><Stop/><Wait seconds="1"/></Script>
</Scene>
