<?xml version="1.0"?>
<!-- A 10 cm bar, 5 cm deep, across a walk at 1.2: the swinging foot rises
     over it, and the body's capsule rolls over it and off (a few frames
     off the ground). The feet went over it by jumps: 12 cm back onto a
     plant as the body came down off it, 10 cm up over it; the knee turned
     64 degrees in a frame. -->
<Scene unit="1" up="y">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="bar" position="0 0.05 2.0" size="3 0.1 0.05"/>
  </Static>
  <Script><Walk to="0 0 5" speed="1.2"/><Stop/></Script>
</Scene>
