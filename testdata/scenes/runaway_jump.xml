<?xml version="1.0"?>
<!-- A jump at 1e6 m/s rises past what the physics holds: the error is the
     scene's, at the step that was running (it was the physics' own
     "ray start is beyond 1e+06", with no place). -->
<Scene>
  <Character/>
  <Static><Plane/></Static>
  <Script>
    <Wait seconds="0.2"/>
    <Jump speed="1e6"/>
    <Wait seconds="1"/>
  </Script>
</Scene>
