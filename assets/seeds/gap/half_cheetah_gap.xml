<!-- Half-cheetah-like planar runner (horizontal torso, back and front legs of 3 segments; 6
     motors). Geometry, joint ranges, stiffness, damping and gears of Gymnasium's HalfCheetah-v5
     half_cheetah.xml (MIT); instead of settotalmass="14" the geoms carry a density that gives
     about the same total mass, and the limit solver parameters are MuJoCo's defaults. Angles in
     radians.
     Gap-crosser seed: placed for the gap terrain, whose platform tops are at z = 0.5 (the floor
     plane here stands in for them; the gap task replaces every world geom with its terrain). -->
<mujoco model="half_cheetah_gap">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <joint armature="0.1" damping="0.01" limited="true" stiffness="8"/>
    <geom contype="1" conaffinity="0" condim="3" density="700" friction="0.4 0.1 0.1" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" pos="0 0 0.5" size="40 40 40" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    <body name="torso" pos="0 0 1.2">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" limited="false" armature="0" damping="0" stiffness="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0" stiffness="0"/>
      <geom name="torso_geom" type="capsule" fromto="-0.5 0 0 0.5 0 0" size="0.046"/>
      <geom name="head_geom" type="capsule" axisangle="0 1 0 0.87" pos="0.6 0 0.1" size="0.046 0.15"/>
      <body name="bthigh" pos="-0.5 0 0">
        <joint name="bthigh" type="hinge" axis="0 1 0" range="-0.52 1.05" stiffness="240" damping="6"/>
        <geom name="bthigh_geom" type="capsule" axisangle="0 1 0 -3.8" pos="0.1 0 -0.13" size="0.046 0.145"/>
        <body name="bshin" pos="0.16 0 -0.25">
          <joint name="bshin" type="hinge" axis="0 1 0" range="-0.785 0.785" stiffness="180" damping="4.5"/>
          <geom name="bshin_geom" type="capsule" axisangle="0 1 0 -2.03" pos="-0.14 0 -0.07" size="0.046 0.15" rgba="0.9 0.6 0.6 1"/>
          <body name="bfoot" pos="-0.28 0 -0.14">
            <joint name="bfoot" type="hinge" axis="0 1 0" range="-0.4 0.785" stiffness="120" damping="3"/>
            <geom name="bfoot_geom" type="capsule" axisangle="0 1 0 -0.27" pos="0.03 0 -0.097" size="0.046 0.094" rgba="0.9 0.6 0.6 1"/>
          </body>
        </body>
      </body>
      <body name="fthigh" pos="0.5 0 0">
        <joint name="fthigh" type="hinge" axis="0 1 0" range="-1 0.7" stiffness="180" damping="4.5"/>
        <geom name="fthigh_geom" type="capsule" axisangle="0 1 0 0.52" pos="-0.07 0 -0.12" size="0.046 0.133"/>
        <body name="fshin" pos="-0.14 0 -0.24">
          <joint name="fshin" type="hinge" axis="0 1 0" range="-1.2 0.87" stiffness="120" damping="3"/>
          <geom name="fshin_geom" type="capsule" axisangle="0 1 0 -0.6" pos="0.065 0 -0.09" size="0.046 0.106" rgba="0.9 0.6 0.6 1"/>
          <body name="ffoot" pos="0.13 0 -0.18">
            <joint name="ffoot" type="hinge" axis="0 1 0" range="-0.5 0.5" stiffness="60" damping="1.5"/>
            <geom name="ffoot_geom" type="capsule" axisangle="0 1 0 -0.6" pos="0.045 0 -0.07" size="0.046 0.07" rgba="0.9 0.6 0.6 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="bthigh" joint="bthigh" gear="120"/>
    <motor name="bshin" joint="bshin" gear="90"/>
    <motor name="bfoot" joint="bfoot" gear="60"/>
    <motor name="fthigh" joint="fthigh" gear="120"/>
    <motor name="fshin" joint="fshin" gear="60"/>
    <motor name="ffoot" joint="ffoot" gear="30"/>
  </actuator>
</mujoco>
