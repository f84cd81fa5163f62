<!-- Gym-style ant: sphere torso, four legs of a fixed auxiliary segment, a hip (about z) and an
     ankle segment; 8 motors. Geometry of Gymnasium's Ant-v5 ant.xml (MIT), with the ankles built
     already bent down by 1 rad (Gym's init_qpos) so that the reference pose lies inside the joint
     ranges (Gym's ranges shifted by 57.3 deg), and motors named after their joints. Angles in
     degrees. -->
<mujoco model="gym_ant">
  <compiler angle="degree" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="0" condim="3" density="5" friction="1 0.5 0.5" margin="0.01" rgba="0.8 0.6 0.4 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom name="floor" type="plane" size="40 40 40" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    <body name="torso" pos="0 0 0.75">
      <freejoint name="root"/>
      <geom name="torso_geom" type="sphere" size="0.25"/>
      <body name="front_left_aux" pos="0 0 0">
        <geom name="front_left_aux_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
        <body name="front_left_hip" pos="0.2 0.2 0">
          <joint name="front_left_hip" type="hinge" axis="0 0 1" range="-30 30"/>
          <geom name="front_left_hip_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
          <body name="front_left_ankle" pos="0.2 0.2 0">
            <joint name="front_left_ankle" type="hinge" axis="-0.7071 0.7071 0" range="-27 13"/>
            <geom name="front_left_ankle_geom" type="capsule" fromto="0 0 0 0.2161 0.2161 -0.476" size="0.08"/>
          </body>
        </body>
      </body>
      <body name="front_right_aux" pos="0 0 0">
        <geom name="front_right_aux_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
        <body name="front_right_hip" pos="-0.2 0.2 0">
          <joint name="front_right_hip" type="hinge" axis="0 0 1" range="-30 30"/>
          <geom name="front_right_hip_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
          <body name="front_right_ankle" pos="-0.2 0.2 0">
            <joint name="front_right_ankle" type="hinge" axis="0.7071 0.7071 0" range="-13 27"/>
            <geom name="front_right_ankle_geom" type="capsule" fromto="0 0 0 -0.2161 0.2161 -0.476" size="0.08"/>
          </body>
        </body>
      </body>
      <body name="back_left_aux" pos="0 0 0">
        <geom name="back_left_aux_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
        <body name="back_left_hip" pos="-0.2 -0.2 0">
          <joint name="back_left_hip" type="hinge" axis="0 0 1" range="-30 30"/>
          <geom name="back_left_hip_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
          <body name="back_left_ankle" pos="-0.2 -0.2 0">
            <joint name="back_left_ankle" type="hinge" axis="-0.7071 0.7071 0" range="-13 27"/>
            <geom name="back_left_ankle_geom" type="capsule" fromto="0 0 0 -0.2161 -0.2161 -0.476" size="0.08"/>
          </body>
        </body>
      </body>
      <body name="back_right_aux" pos="0 0 0">
        <geom name="back_right_aux_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
        <body name="back_right_hip" pos="0.2 -0.2 0">
          <joint name="back_right_hip" type="hinge" axis="0 0 1" range="-30 30"/>
          <geom name="back_right_hip_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
          <body name="back_right_ankle" pos="0.2 -0.2 0">
            <joint name="back_right_ankle" type="hinge" axis="0.7071 0.7071 0" range="-27 13"/>
            <geom name="back_right_ankle_geom" type="capsule" fromto="0 0 0 0.2161 -0.2161 -0.476" size="0.08"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="front_left_hip" joint="front_left_hip" gear="150"/>
    <motor name="front_left_ankle" joint="front_left_ankle" gear="150"/>
    <motor name="front_right_hip" joint="front_right_hip" gear="150"/>
    <motor name="front_right_ankle" joint="front_right_ankle" gear="150"/>
    <motor name="back_left_hip" joint="back_left_hip" gear="150"/>
    <motor name="back_left_ankle" joint="back_left_ankle" gear="150"/>
    <motor name="back_right_hip" joint="back_right_hip" gear="150"/>
    <motor name="back_right_ankle" joint="back_right_ankle" gear="150"/>
  </actuator>
</mujoco>
