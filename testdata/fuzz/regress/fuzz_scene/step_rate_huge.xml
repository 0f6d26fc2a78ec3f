<Scene unit="0" up="x" step_rate="0010000000000000000000000000000000000000000000000000000000001.5" gravity="1 2">
  hCa<racter/><Character scale="-1"/>
  <Static><Plane normal="0 0 0"/><Box position="0 0 0" size="1 0 1"/><Mesh path=""/><Sphere/></Static>
  <Script><Walk/><Turn heading="nan"/><Wait seconds="-1"/><Play action=""/></Script>
  <Features><IK iterations="1e9"/><Unknown/></Features>
</Scene>
