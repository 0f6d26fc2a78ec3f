<?xml version="1.0"?>
<Scene unit="0.01" up="z" gravity="0, 0, -980" step_rate="120">
  <Character config="hero" model="hero.glb" scale="2" up="y" position="1 2 0" heading="90"/>
  <Static>
    <Plane name="floor" normal="0 0 1" friction="1" restitution="0"/>
    <Box name="crate" position="1 1 0.5" size="1 1 1" rotation="0 0 45"/>
    <Mesh name="rock" path="rock.obj" scale="2" position="5 0 0"/>
  </Static>
  <Script>
    <Walk to="3 0 0" speed="1.2"/><Run to="6 0 0"/><Turn heading="-90"/>
    <Jump speed="3"/><Wait seconds="0.5"/><Play action="wave"/><Stop/>
  </Script>
  <Features>
    <Locomotion enabled="true" walk_speed="1" run_speed="3" step_time="0.5" step_time_run="0.3"/>
    <Duck ray="2" margin="0.1" lookahead="0.5"/><Touch enabled="false" radius="0.5"/>
    <Feet ray_up="0.5" ray_down="1" offset="0.05" swing_lift="0.1"/>
    <Skirt radius="0.03" half_height="0.07" mass="0.2" stiffness="40" damping="2" x_min="-1" x_max="1" y_min="-0.5" y_max="0.5"/>
    <Landing scale="0.2" min="1"/><Smoothing time="0.1"/><IK iterations="32" tolerance="0.001"/>
  </Features>
</Scene>
