<?xml version="1.0"?>
<!-- The embedded character scaled to 1.8 mm: smaller than the physics
     holds (its feet's queries would be 7 micrometres), an error at its
     scale. -->
<Scene unit="1">
  <Character position="0 0 0" scale="0.001"/>
  <Static><Plane/></Static>
  <Script><Walk to="0 0 0.01"/></Script>
</Scene>
