<?xml version="1.0"?>
<!-- The embedded character walks 4 m on level ground at 1.2 m/s and stops.
     Its walk keys roll the foot behind the body onto its toes: held flat
     there, the leg behind pulled the hips 0.07 H down at every step (a
     13 cm bob, the walk a crouch); a planted foot now keeps the keys' heel
     lift, and the hips come down ahead of each landing. -->
<Scene unit="1" up="y">
  <Character/>
  <Static><Plane name="floor" normal="0 1 0"/></Static>
  <Script><Walk to="0 0 4" speed="1.2"/><Stop/><Wait seconds="0.5"/></Script>
</Scene>
