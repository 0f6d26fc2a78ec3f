<?xml version="1.0"?>
<!-- The embedded character runs 20 m on flat ground at 4 m/s, a full run
     (run factor 1) after the first few steps: each foot comes down from
     its swing, holds its ground point through the middle of its step and
     lifts off, with a flight between the steps. -->
<Scene unit="1" up="y" step_rate="60">
  <Character position="0 0 0" heading="0"/>
  <Static><Plane name="floor" normal="0 1 0"/></Static>
  <Script><Run to="0 0 20" speed="4"/></Script>
  <Features>
    <Locomotion walk_speed="1.2" run_speed="4.0" step_time="0.55" step_time_run="0.3"/>
  </Features>
</Scene>
