<?xml version="1.0"?>
<!-- The embedded character (1.825 tall) walks under a slab 3 deep whose
     underside is 1.4 up, lower than its neck: the ceiling rays start at the
     hips' height, so the slab is seen from under it all the way through
     (from the neck's height, inside the slab, they missed it, and the duck
     let go halfway under: head and chest 0.19 into it). -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="slab" position="0 1.5 3" size="3 0.2 3"/>
  </Static>
  <Script><Walk to="0 0 6" speed="1"/></Script>
</Scene>
