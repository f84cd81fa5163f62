<!-- Transform2Act-style ant with 2-segment legs: the starting ant's four horizontal limbs, each
     with a child limb angled down and out (as T2A's design policy grows them; names follow
     T2A's tree-path scheme); 8 motors. Angles in degrees. -->
<mujoco model="t2a_ant_two_segment">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="0" condim="3" density="5" friction="1 0.5 0.5" margin="0.01" rgba="0.98 0.54 0.56 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="200 200 0.125" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    <body name="0" pos="0 0 0.55">
      <freejoint name="root"/>
      <geom name="0_geom" type="sphere" size="0.25"/>
      <body name="1" pos="0 0 0">
        <joint name="1_joint" type="hinge" axis="-0.7071 0.7071 0" range="-30 30"/>
        <geom name="1_geom" type="capsule" fromto="0 0 0 0.4 0.4 0" size="0.08"/>
        <body name="11" pos="0.4 0.4 0">
          <joint name="11_joint" type="hinge" axis="-0.7071 0.7071 0" range="-30 30"/>
          <geom name="11_geom" type="capsule" fromto="0 0 0 0.2 0.2 -0.35" size="0.08"/>
        </body>
      </body>
      <body name="2" pos="0 0 0">
        <joint name="2_joint" type="hinge" axis="-0.7071 -0.7071 0" range="-30 30"/>
        <geom name="2_geom" type="capsule" fromto="0 0 0 -0.4 0.4 0" size="0.08"/>
        <body name="21" pos="-0.4 0.4 0">
          <joint name="21_joint" type="hinge" axis="-0.7071 -0.7071 0" range="-30 30"/>
          <geom name="21_geom" type="capsule" fromto="0 0 0 -0.2 0.2 -0.35" size="0.08"/>
        </body>
      </body>
      <body name="3" pos="0 0 0">
        <joint name="3_joint" type="hinge" axis="0.7071 -0.7071 0" range="-30 30"/>
        <geom name="3_geom" type="capsule" fromto="0 0 0 -0.4 -0.4 0" size="0.08"/>
        <body name="31" pos="-0.4 -0.4 0">
          <joint name="31_joint" type="hinge" axis="0.7071 -0.7071 0" range="-30 30"/>
          <geom name="31_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 -0.35" size="0.08"/>
        </body>
      </body>
      <body name="4" pos="0 0 0">
        <joint name="4_joint" type="hinge" axis="0.7071 0.7071 0" range="-30 30"/>
        <geom name="4_geom" type="capsule" fromto="0 0 0 0.4 -0.4 0" size="0.08"/>
        <body name="41" pos="0.4 -0.4 0">
          <joint name="41_joint" type="hinge" axis="0.7071 0.7071 0" range="-30 30"/>
          <geom name="41_geom" type="capsule" fromto="0 0 0 0.2 -0.2 -0.35" size="0.08"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="1_joint" joint="1_joint" gear="150"/>
    <motor name="11_joint" joint="11_joint" gear="150"/>
    <motor name="2_joint" joint="2_joint" gear="150"/>
    <motor name="21_joint" joint="21_joint" gear="150"/>
    <motor name="3_joint" joint="3_joint" gear="150"/>
    <motor name="31_joint" joint="31_joint" gear="150"/>
    <motor name="4_joint" joint="4_joint" gear="150"/>
    <motor name="41_joint" joint="41_joint" gear="150"/>
  </actuator>
</mujoco>
