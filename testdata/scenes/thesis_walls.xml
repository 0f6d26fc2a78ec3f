<?xml version="1.0"?>
<!-- The reference character runs past a wall on its right, under a beam,
     past a wall on its left, and turns: each hand reaches for its own wall
     and lets go where the wall ends. The hands went into the walls on the
     way there (the fingers first), and a hand whose wall ended was held
     back at its last point. -->
<Scene unit="1" up="y" step_rate="60">
  <Character config="../../../shared/testdata/thesis/animations/protagonist"
             model="../../../shared/testdata/thesis/models/protagonist.fbx"
             up="z" scale="0.05" position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="wall_right" position="-1.0 2 6" size="0.3 4 5"/>
    <Box name="beam" position="0 3.35 12" size="4 0.3 0.4"/>
    <Box name="wall_left" position="1.0 2 17" size="0.3 4 4"/>
  </Static>
  <Script>
    <Walk to="0 0 10"/><Run to="0 0 20"/><Turn heading="-90"/>
    <Walk to="-4 0 20"/><Stop/><Wait seconds="0.5"/>
  </Script>
</Scene>
