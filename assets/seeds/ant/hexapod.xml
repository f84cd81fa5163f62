<!-- Hexapod (a six-legged ant variant): capsule torso along x, six legs of a hip segment
     (swing about z) and a shank angled down and out (lift about the leg's horizontal axis);
     12 motors. Free root. Angles in degrees. -->
<mujoco model="hexapod">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="0" condim="3" density="5" friction="1 0.5 0.5" margin="0.01" rgba="0.6 0.7 0.5 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="200 200 0.125" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    <body name="torso" pos="0 0 0.5">
      <freejoint name="root"/>
      <geom name="torso_geom" type="capsule" fromto="-0.45 0 0 0.45 0 0" size="0.12"/>
      <body name="front_left_hip" pos="0.35 0.1 0">
        <joint name="front_left_hip" type="hinge" axis="0 0 1" range="-30 30"/>
        <geom name="front_left_hip_geom" type="capsule" fromto="0 0 0 0 0.25 0" size="0.06"/>
        <body name="front_left_knee" pos="0 0.25 0">
          <joint name="front_left_knee" type="hinge" axis="-1 0 0" range="-30 30"/>
          <geom name="front_left_knee_geom" type="capsule" fromto="0 0 0 0 0.15 -0.3" size="0.06"/>
        </body>
      </body>
      <body name="mid_left_hip" pos="0 0.1 0">
        <joint name="mid_left_hip" type="hinge" axis="0 0 1" range="-30 30"/>
        <geom name="mid_left_hip_geom" type="capsule" fromto="0 0 0 0 0.25 0" size="0.06"/>
        <body name="mid_left_knee" pos="0 0.25 0">
          <joint name="mid_left_knee" type="hinge" axis="-1 0 0" range="-30 30"/>
          <geom name="mid_left_knee_geom" type="capsule" fromto="0 0 0 0 0.15 -0.3" size="0.06"/>
        </body>
      </body>
      <body name="rear_left_hip" pos="-0.35 0.1 0">
        <joint name="rear_left_hip" type="hinge" axis="0 0 1" range="-30 30"/>
        <geom name="rear_left_hip_geom" type="capsule" fromto="0 0 0 0 0.25 0" size="0.06"/>
        <body name="rear_left_knee" pos="0 0.25 0">
          <joint name="rear_left_knee" type="hinge" axis="-1 0 0" range="-30 30"/>
          <geom name="rear_left_knee_geom" type="capsule" fromto="0 0 0 0 0.15 -0.3" size="0.06"/>
        </body>
      </body>
      <body name="front_right_hip" pos="0.35 -0.1 0">
        <joint name="front_right_hip" type="hinge" axis="0 0 1" range="-30 30"/>
        <geom name="front_right_hip_geom" type="capsule" fromto="0 0 0 0 -0.25 0" size="0.06"/>
        <body name="front_right_knee" pos="0 -0.25 0">
          <joint name="front_right_knee" type="hinge" axis="1 0 0" range="-30 30"/>
          <geom name="front_right_knee_geom" type="capsule" fromto="0 0 0 0 -0.15 -0.3" size="0.06"/>
        </body>
      </body>
      <body name="mid_right_hip" pos="0 -0.1 0">
        <joint name="mid_right_hip" type="hinge" axis="0 0 1" range="-30 30"/>
        <geom name="mid_right_hip_geom" type="capsule" fromto="0 0 0 0 -0.25 0" size="0.06"/>
        <body name="mid_right_knee" pos="0 -0.25 0">
          <joint name="mid_right_knee" type="hinge" axis="1 0 0" range="-30 30"/>
          <geom name="mid_right_knee_geom" type="capsule" fromto="0 0 0 0 -0.15 -0.3" size="0.06"/>
        </body>
      </body>
      <body name="rear_right_hip" pos="-0.35 -0.1 0">
        <joint name="rear_right_hip" type="hinge" axis="0 0 1" range="-30 30"/>
        <geom name="rear_right_hip_geom" type="capsule" fromto="0 0 0 0 -0.25 0" size="0.06"/>
        <body name="rear_right_knee" pos="0 -0.25 0">
          <joint name="rear_right_knee" type="hinge" axis="1 0 0" range="-30 30"/>
          <geom name="rear_right_knee_geom" type="capsule" fromto="0 0 0 0 -0.15 -0.3" size="0.06"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="front_left_hip" joint="front_left_hip" gear="100"/>
    <motor name="front_left_knee" joint="front_left_knee" gear="100"/>
    <motor name="mid_left_hip" joint="mid_left_hip" gear="100"/>
    <motor name="mid_left_knee" joint="mid_left_knee" gear="100"/>
    <motor name="rear_left_hip" joint="rear_left_hip" gear="100"/>
    <motor name="rear_left_knee" joint="rear_left_knee" gear="100"/>
    <motor name="front_right_hip" joint="front_right_hip" gear="100"/>
    <motor name="front_right_knee" joint="front_right_knee" gear="100"/>
    <motor name="mid_right_hip" joint="mid_right_hip" gear="100"/>
    <motor name="mid_right_knee" joint="mid_right_knee" gear="100"/>
    <motor name="rear_right_hip" joint="rear_right_hip" gear="100"/>
    <motor name="rear_right_knee" joint="rear_right_knee" gear="100"/>
  </actuator>
</mujoco>
