<!-- 5-link swimmer: five 0.6 m capsules (3 m long in all), 4 motors. Angles in degrees. -->
<mujoco model="swimmer5">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" density="4000" viscosity="0.1" integrator="RK4"/>
  <default>
    <joint armature="0.1"/>
    <geom contype="0" conaffinity="0" condim="1" density="1000" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="40 40 0.1" condim="3" rgba="0.8 0.9 0.8 1"/>
    <body name="seg0" pos="0 0 0">
      <joint name="slider1" type="slide" axis="1 0 0"/>
      <joint name="slider2" type="slide" axis="0 1 0"/>
      <joint name="rot0" type="hinge" axis="0 0 1"/>
      <geom name="seg0_geom" type="capsule" fromto="0 0 0 -0.6 0 0" size="0.1"/>
      <body name="seg1" pos="-0.6 0 0">
        <joint name="rot1" type="hinge" axis="0 0 1" limited="true" range="-100 100"/>
        <geom name="seg1_geom" type="capsule" fromto="0 0 0 -0.6 0 0" size="0.1"/>
        <body name="seg2" pos="-0.6 0 0">
          <joint name="rot2" type="hinge" axis="0 0 1" limited="true" range="-100 100"/>
          <geom name="seg2_geom" type="capsule" fromto="0 0 0 -0.6 0 0" size="0.1"/>
          <body name="seg3" pos="-0.6 0 0">
            <joint name="rot3" type="hinge" axis="0 0 1" limited="true" range="-100 100"/>
            <geom name="seg3_geom" type="capsule" fromto="0 0 0 -0.6 0 0" size="0.1"/>
            <body name="seg4" pos="-0.6 0 0">
              <joint name="rot4" type="hinge" axis="0 0 1" limited="true" range="-100 100"/>
              <geom name="seg4_geom" type="capsule" fromto="0 0 0 -0.6 0 0" size="0.1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="rot1" joint="rot1" gear="120"/>
    <motor name="rot2" joint="rot2" gear="120"/>
    <motor name="rot3" joint="rot3" gear="120"/>
    <motor name="rot4" joint="rot4" gear="120"/>
  </actuator>
</mujoco>
