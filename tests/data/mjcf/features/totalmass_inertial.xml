<!-- settotalmass with an explicit <inertial>: the canonical writer divides explicit masses by the
     scale factor, so the round trip agrees to rounding (not bit for bit); see docs/mjcf.md. -->
<mujoco model="totalmass_inertial">
  <compiler angle="radian" settotalmass="12"/>
  <worldbody>
    <body name="torso" pos="0 0 1">
      <freejoint/>
      <geom name="t" type="sphere" size="0.1"/>
      <body name="arm" pos="0.2 0 0">
        <joint name="shoulder" axis="0 1 0"/>
        <inertial pos="0.1 0 0" mass="0.9" diaginertia="0.01 0.012 0.003"/>
        <geom name="a" type="capsule" size="0.03" fromto="0 0 0 0.3 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="shoulder" gear="10"/>
  </actuator>
</mujoco>
