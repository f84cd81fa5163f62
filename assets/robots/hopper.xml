<!-- Transform2Act "2D Locomotion" (hopper) starting robot: a 2-body stick, torso + one leg,
     one motor. Converted from Transform2Act assets/mujoco_envs/hopper.xml (global coordinates)
     to local coordinates; same masses (3.6652 + 4.0579 kg). Angles in radians. -->
<mujoco model="hopper">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="1" condim="1" margin="0.001" solimp="0.8 0.8 0.01 0.5 2" solref="0.02 1" rgba="0.98 0.54 0.56 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="200 200 0.125" condim="3" rgba="0.8 0.9 0.8 1"/>
    <body name="0" pos="0 0 1.25">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" armature="0" damping="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" ref="1.25" limited="false" armature="0" damping="0"/>
      <joint name="0_joint" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0"/>
      <geom name="0_geom" type="capsule" fromto="0 0 0.2 0 0 -0.2" size="0.05" friction="0.9 0.005 0.0001"/>
      <body name="1" pos="0 0 -0.2">
        <joint name="1_joint" type="hinge" axis="0 -1 0" range="-6.283185 6.283185"/>
        <geom name="1_geom" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.05" friction="2 0.005 0.0001"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="1_joint" joint="1_joint" gear="200"/>
  </actuator>
</mujoco>
