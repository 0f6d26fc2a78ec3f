<?xml version="1.0"?>
<!-- The embedded character walks, crouches, waves and walks on: the wave
     blends in with a spring that overshoots, swinging the right arm up past
     its pose and bending the elbow a little the wrong way, past its limit. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static><Plane name="floor" normal="0 1 0"/></Static>
  <Script>
    <Walk to="0 0 3" speed="1.2"/>
    <Play action="crouch"/>
    <Play action="wave"/>
    <Walk to="0 0 6" speed="1.2"/>
    <Play action="jump"/>
    <Stop/>
  </Script>
</Scene>
