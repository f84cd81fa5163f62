<!-- Transform2Act "3D Locomotion" (ant) starting robot: a sphere torso with 4 single-segment
     horizontal limbs, 4 motors. Converted from Transform2Act assets/mujoco_envs/ant.xml (global
     coordinates) to local coordinates; same masses (torso 0.3272 kg, limbs 0.0676 kg each).
     T2A's file puts the torso at z = 0 and its environment sets z := 0.4 at every reset; the
     torso is written at z = 0.4 here (the ant task places it there anyway). Angles in degrees. -->
<mujoco model="ant">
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
    <body name="0" pos="0 0 0.4">
      <freejoint name="root"/>
      <geom name="0_geom" type="sphere" size="0.25"/>
      <body name="1" pos="0 0 0">
        <joint name="1_joint" type="hinge" axis="-0.7071068 0.7071068 0" range="-30 30"/>
        <geom name="1_geom" type="capsule" fromto="0 0 0 0.4 0.4 0" size="0.08"/>
      </body>
      <body name="2" pos="0 0 0">
        <joint name="2_joint" type="hinge" axis="-0.7071068 -0.7071068 0" range="-30 30"/>
        <geom name="2_geom" type="capsule" fromto="0 0 0 -0.4 0.4 0" size="0.08"/>
      </body>
      <body name="3" pos="0 0 0">
        <joint name="3_joint" type="hinge" axis="0.7071068 -0.7071068 0" range="-30 30"/>
        <geom name="3_geom" type="capsule" fromto="0 0 0 -0.4 -0.4 0" size="0.08"/>
      </body>
      <body name="4" pos="0 0 0">
        <joint name="4_joint" type="hinge" axis="0.7071068 0.7071068 0" range="-30 30"/>
        <geom name="4_geom" type="capsule" fromto="0 0 0 0.4 -0.4 0" size="0.08"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="1_joint" joint="1_joint" gear="150"/>
    <motor name="2_joint" joint="2_joint" gear="150"/>
    <motor name="3_joint" joint="3_joint" gear="150"/>
    <motor name="4_joint" joint="4_joint" gear="150"/>
  </actuator>
</mujoco>
