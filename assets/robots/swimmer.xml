<!-- Transform2Act "Swimmer" starting robot: 2 capsule segments along -y in a viscous fluid,
     one motor. Converted from Transform2Act assets/mujoco_envs/swimmer.xml (global coordinates)
     to local coordinates; `collision="predefined"` (removed in MuJoCo 3) is replaced by
     contype = conaffinity = 0 on every geom, which is what it meant (no contact pairs). Segment
     masses 22.2509 kg. Angles in degrees. -->
<mujoco model="swimmer">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" density="4000" viscosity="0.1" integrator="RK4"/>
  <default>
    <joint armature="0.1"/>
    <geom contype="0" conaffinity="0" condim="1" margin="0.001" rgba="0.98 0.54 0.56 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="40 40 0.1" condim="3" rgba="0.8 0.9 0.8 1"/>
    <body name="0" pos="0 0 0">
      <joint name="slider1" type="slide" axis="1 0 0"/>
      <joint name="slider2" type="slide" axis="0 1 0"/>
      <joint name="0_joint" type="hinge" axis="0 0 1"/>
      <geom name="0_geom" type="capsule" fromto="0 0 0 0 -1 0" size="0.08" density="1000"/>
      <body name="1" pos="0 -1 0">
        <joint name="1_joint" type="hinge" axis="0 0 1" limited="true" range="-100 100"/>
        <geom name="1_geom" type="capsule" fromto="0 0 0 0 -1 0" size="0.08" density="1000"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="1_joint" joint="1_joint" gear="150"/>
  </actuator>
</mujoco>
