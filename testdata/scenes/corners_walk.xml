<?xml version="1.0"?>
<!-- The embedded character walks a square's three sides and then straight
     back along the last: two right-angle corners and a reversal at
     1.2 m/s. At the corners a planted foot on its ball, the body turned
     50 degrees from it, lay past its ankle's limit and turned 51 degrees in
     a frame; in the reversal a swinging foot was drawn toward a plant long
     gone and snapped 21 cm back as it planted. -->
<Scene unit="1" up="y">
  <Character/>
  <Static><Plane name="floor" normal="0 1 0"/></Static>
  <Script>
    <Walk to="0 0 4" speed="1.2"/><Walk to="3 0 4" speed="1.2"/>
    <Walk to="3 0 7" speed="1.2"/><Walk to="3 0 3" speed="1.2"/>
    <Stop/><Wait seconds="1"/>
  </Script>
</Scene>
