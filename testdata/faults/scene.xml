<?xml version="1.0"?>
<!-- Every kind of object and step, and a mesh that loads (rock.obj). -->
<Scene unit="1" up="y" gravity="0 -9.8 0" step_rate="60">
  <Character position="0 0 0" heading="10"/>
  <Static>
    <Plane name="ground" normal="0 1 0"/>
    <Box name="crate" position="2 0.5 3" size="1 1 1" rotation="0 30 0"/>
    <Mesh name="rock" path="rock.obj" position="-2 0 2" scale="0.5"/>
  </Static>
  <Script>
    <Walk to="0 0 1" speed="1"/><Run to="0 0 2"/><Turn heading="45"/><Jump/>
    <Wait seconds="0.1"/><Play action="wave"/><Stop/>
  </Script>
  <Features>
    <Locomotion walk_speed="1.2" run_speed="4"/><Duck ray="2"/><Touch radius="0.5"/>
    <Feet offset="0.05"/><Skirt radius="0.03"/><Landing scale="0.17"/>
    <Smoothing time="0.1"/><IK iterations="20" tolerance="0.001"/>
  </Features>
</Scene>
