<!-- NGE / dm_control-style planar hopper: torso, pelvis (waist joint), thigh, calf and a
     horizontal foot; 4 motors. Geometry, ranges and gears of Neural Graph Evolution's
     env/assets/common/hopper.xml (itself dm_control's hopper), without its includes, sensors
     and cameras; the knee range starts at -5 deg instead of 5 so that the reference pose (straight
     leg) lies inside it. Angles in degrees. -->
<mujoco model="nge_hopper">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <joint type="hinge" axis="0 1 0" limited="true" damping="0.05" armature="0.2"/>
    <geom type="capsule" contype="1" conaffinity="1" condim="3" rgba="0.7 0.5 0.3 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="50 50 0.2" rgba="0.8 0.9 0.8 1"/>
    <body name="torso" pos="0 0 1">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" damping="0" armature="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" limited="false" damping="0" armature="0"/>
      <joint name="rooty" type="hinge" axis="0 1 0" limited="false" damping="0" armature="0"/>
      <geom name="torso_geom" fromto="0 0 -0.05 0 0 0.2" size="0.0653"/>
      <geom name="nose_geom" fromto="0.08 0 0.13 0.15 0 0.14" size="0.03"/>
      <body name="pelvis" pos="0 0 -0.05">
        <joint name="waist" range="-30 30"/>
        <geom name="pelvis_geom" fromto="0 0 0 0 0 -0.15" size="0.065"/>
        <body name="thigh" pos="0 0 -0.2">
          <joint name="hip" range="-170 10"/>
          <geom name="thigh_geom" fromto="0 0 0 0 0 -0.33" size="0.04"/>
          <body name="calf" pos="0 0 -0.33">
            <joint name="knee" range="-5 150"/>
            <geom name="calf_geom" fromto="0 0 0 0 0 -0.32" size="0.03"/>
            <body name="foot" pos="0 0 -0.32">
              <joint name="ankle" range="-45 45"/>
              <geom name="foot_geom" fromto="-0.08 0 0 0.17 0 0" size="0.04"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="waist" joint="waist" gear="30"/>
    <motor name="hip" joint="hip" gear="40"/>
    <motor name="knee" joint="knee" gear="30"/>
    <motor name="ankle" joint="ankle" gear="10"/>
  </actuator>
</mujoco>
