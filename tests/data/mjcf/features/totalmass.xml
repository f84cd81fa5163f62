<!-- settotalmass with all masses from geoms (the canonical round trip is exact). -->
<mujoco model="totalmass">
  <compiler angle="radian" settotalmass="7.5"/>
  <worldbody>
    <body name="torso" pos="0 0 1">
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <geom name="t" type="box" size="0.2 0.1 0.05"/>
      <body name="leg" pos="0 0 -0.05">
        <joint name="hip" axis="0 1 0" range="-1 1"/>
        <geom name="l" type="capsule" size="0.03" fromto="0 0 0 0 0 -0.4"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="hip" gear="30"/>
  </actuator>
</mujoco>
