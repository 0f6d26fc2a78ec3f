<?xml version="1.0"?>
<!-- A skirt the physics cannot hold: its spring past 1e6 N m/rad and a
     swing limit past a half turn, each an error at its attribute (they
     failed as "physics:" messages without a place). -->
<Scene>
  <Character/>
  <Static><Plane/></Static>
  <Script><Wait seconds="1"/></Script>
  <Features>
    <Skirt stiffness="2e6" x_min="-3.2"/>
  </Features>
</Scene>
