<!-- Mass properties: explicit <inertial> (diagonal with orientation, and full), several geoms
     in one body with different orientations (principal axes by eigen-decomposition), mass
     given on a geom, a zero-density geom, a body whose inertial comes from geoms by default. -->
<mujoco model="inertia">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <worldbody>
    <body name="a" pos="0 0 1">
      <freejoint/>
      <geom name="a0" type="box" size="0.1 0.2 0.3" pos="0.1 0 0" euler="0.3 0.1 0.7"/>
      <geom name="a1" type="capsule" size="0.05 0.2" pos="-0.1 0.2 0" quat="0.9 0.1 0.3 0.2"/>
      <geom name="a2" type="ellipsoid" size="0.05 0.1 0.15" pos="0 -0.1 0.2" mass="2.5"/>
      <geom name="a3" type="cylinder" size="0.04 0.1" pos="0 0 -0.3" density="0"/>
      <body name="b" pos="0.5 0 0">
        <joint name="jb" axis="0 0 1"/>
        <inertial pos="0.1 0.02 0" quat="0.8 0.2 0.1 0.3" mass="1.5" diaginertia="0.02 0.03 0.04"/>
        <geom name="b0" type="sphere" size="0.05"/>
      </body>
      <body name="c" pos="-0.5 0 0">
        <joint name="jc" axis="1 0 0"/>
        <inertial pos="0 0 -0.1" mass="0.7" fullinertia="0.03 0.04 0.05 0.001 -0.002 0.003"/>
      </body>
      <body name="d" pos="0 0.5 0">
        <joint name="jd" axis="0 1 0"/>
        <geom name="d0" type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
        <geom name="d1" type="capsule" fromto="0.3 0 0 0.3 0.3 0" size="0.03"/>
        <geom name="d2" type="sphere" size="0.06" pos="0.3 0.3 0" mass="0.4"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="jb" gear="1"/>
    <motor joint="jc" gear="1"/>
    <motor joint="jd" gear="1"/>
  </actuator>
</mujoco>
