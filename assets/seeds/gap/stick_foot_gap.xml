<!-- Transform2Act-style 3-body hopper: the starting stick (torso + leg) with a longer leg that
     can stand (root 0.95 m above its foot) and a forward-pointing foot segment, as T2A's design
     policy grows it (child limb continuing the parent's offset, then bent). Angles in degrees.
     Gap-crosser seed: placed for the gap terrain, whose platform tops are at z = 0.5 (the floor
     plane here stands in for them; the gap task replaces every world geom with its terrain). -->
<mujoco model="stick_foot_gap">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="1" condim="1" margin="0.001" solimp="0.8 0.8 0.01 0.5 2" solref="0.02 1" rgba="0.98 0.54 0.56 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 0.5" size="200 200 0.125" condim="3" rgba="0.8 0.9 0.8 1"/>
    <body name="0" pos="0 0 1.55">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" armature="0" damping="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" limited="false" armature="0" damping="0"/>
      <joint name="0_joint" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0"/>
      <geom name="0_geom" type="capsule" fromto="0 0 0.2 0 0 -0.2" size="0.05" friction="0.9"/>
      <body name="1" pos="0 0 -0.2">
        <joint name="1_joint" type="hinge" axis="0 -1 0" range="-150 0"/>
        <geom name="1_geom" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.05"/>
        <body name="11" pos="0 0 -0.45">
          <joint name="11_joint" type="hinge" axis="0 -1 0" range="-60 60"/>
          <geom name="11_geom" type="capsule" fromto="0 0 0 0 0 -0.25" size="0.04"/>
          <geom name="11_foot" type="capsule" fromto="-0.05 0 -0.25 0.2 0 -0.25" size="0.05" friction="2"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="1_joint" joint="1_joint" gear="200"/>
    <motor name="11_joint" joint="11_joint" gear="200"/>
  </actuator>
</mujoco>
