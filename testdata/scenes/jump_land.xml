<?xml version="1.0"?>
<!-- The embedded character jumps in place and lands softly (the default
     scene's landing scale): the landing's land action blends in over the
     smoothing time. Its own blend-in is 0 s, and played so it snapped the
     hips 0.18 down into its first key the frame the feet touched down
     (584 H/s^2), whatever the fall. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static><Plane name="floor" normal="0 1 0"/></Static>
  <Script><Jump speed="1.3"/><Wait seconds="1.5"/></Script>
  <Features><Landing scale="0.17"/></Features>
</Scene>
