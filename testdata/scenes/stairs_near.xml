<?xml version="1.0"?>
<!-- testdata/scenes/stairs.xml's three 0.15 steps with the first riser 2.0
     ahead: the left foot's step ends just short of it, and the foot comes
     down from above in front of it. The toes stay short of the riser (they
     went 8 cm into the step as the foot planted). -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static>
    <Plane name="floor" normal="0 1 0"/>
    <Box name="s1" position="0 0.075 2.15" size="3 0.15 0.3"/>
    <Box name="s2" position="0 0.15 2.45" size="3 0.3 0.3"/>
    <Box name="s3" position="0 0.225 2.75" size="3 0.45 0.3"/>
    <Box name="s4" position="0 0.3 4.0" size="3 0.6 2.2"/>
  </Static>
  <Script><Walk to="0 0 4" speed="1"/><Stop/></Script>
</Scene>
