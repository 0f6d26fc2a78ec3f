<?xml version="1.0"?>
<!-- The embedded character walks on flat ground and stops: every step
     plants a foot ahead of the body, and the hips must come down with it
     smoothly, not at the switch of stance. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static><Plane name="floor" normal="0 1 0"/></Static>
  <Script><Walk to="0 0 12"/><Stop/></Script>
</Scene>
