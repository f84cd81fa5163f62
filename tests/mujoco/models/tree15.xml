<mujoco model="tree15">
  <compiler angle="degree" inertiafromgeom="true"/>
  <option timestep="0.01" integrator="RK4"/>
  <default>
    <joint type="hinge" limited="true" range="-60 60" armature="0.1" damping="0.5"/>
    <geom type="capsule" size="0.04" density="1000" friction="1 0.5 0.5" contype="1" conaffinity="0"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="20"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="40 40 0.1" conaffinity="1"/>
    <body name="torso" pos="0 0 0.25">
      <joint name="root" type="free" limited="false" armature="0" damping="0"/>
      <geom name="torso_geom" type="sphere" size="0.1"/>
      <body name="l0s0" pos="0.084853 0.084853 0">
        <joint name="l0s0_j" axis="0 0 1"/>
        <geom name="l0s0_g" fromto="0 0 0 0.141421 0.141421 0"/>
        <body name="l0s1" pos="0.141421 0.141421 0">
          <joint name="l0s1_j" axis="-0.707107 0.707107 0"/>
          <geom name="l0s1_g" fromto="0 0 0 0.141421 0.141421 0"/>
          <body name="l0s2" pos="0.141421 0.141421 0">
            <joint name="l0s2_j" axis="0 0 1"/>
            <geom name="l0s2_g" fromto="0 0 0 0.141421 0.141421 0"/>
            <body name="l0s3" pos="0.141421 0.141421 0">
              <joint name="l0s3_j" axis="-0.707107 0.707107 0"/>
              <geom name="l0s3_g" fromto="0 0 0 0.141421 0.141421 0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="l1s0" pos="-0.084853 0.084853 0">
        <joint name="l1s0_j" axis="0 0 1"/>
        <geom name="l1s0_g" fromto="0 0 0 -0.141421 0.141421 0"/>
        <body name="l1s1" pos="-0.141421 0.141421 0">
          <joint name="l1s1_j" axis="-0.707107 -0.707107 0"/>
          <geom name="l1s1_g" fromto="0 0 0 -0.141421 0.141421 0"/>
          <body name="l1s2" pos="-0.141421 0.141421 0">
            <joint name="l1s2_j" axis="0 0 1"/>
            <geom name="l1s2_g" fromto="0 0 0 -0.141421 0.141421 0"/>
            <body name="l1s3" pos="-0.141421 0.141421 0">
              <joint name="l1s3_j" axis="-0.707107 -0.707107 0"/>
              <geom name="l1s3_g" fromto="0 0 0 -0.141421 0.141421 0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="l2s0" pos="-0.084853 -0.084853 0">
        <joint name="l2s0_j" axis="0 0 1"/>
        <geom name="l2s0_g" fromto="0 0 0 -0.141421 -0.141421 0"/>
        <body name="l2s1" pos="-0.141421 -0.141421 0">
          <joint name="l2s1_j" axis="0.707107 -0.707107 0"/>
          <geom name="l2s1_g" fromto="0 0 0 -0.141421 -0.141421 0"/>
          <body name="l2s2" pos="-0.141421 -0.141421 0">
            <joint name="l2s2_j" axis="0 0 1"/>
            <geom name="l2s2_g" fromto="0 0 0 -0.141421 -0.141421 0"/>
          </body>
        </body>
      </body>
      <body name="l3s0" pos="0.084853 -0.084853 0">
        <joint name="l3s0_j" axis="0 0 1"/>
        <geom name="l3s0_g" fromto="0 0 0 0.141421 -0.141421 0"/>
        <body name="l3s1" pos="0.141421 -0.141421 0">
          <joint name="l3s1_j" axis="0.707107 0.707107 0"/>
          <geom name="l3s1_g" fromto="0 0 0 0.141421 -0.141421 0"/>
          <body name="l3s2" pos="0.141421 -0.141421 0">
            <joint name="l3s2_j" axis="0 0 1"/>
            <geom name="l3s2_g" fromto="0 0 0 0.141421 -0.141421 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="l0s0_m" joint="l0s0_j"/>
    <motor name="l0s1_m" joint="l0s1_j"/>
    <motor name="l0s2_m" joint="l0s2_j"/>
    <motor name="l0s3_m" joint="l0s3_j"/>
    <motor name="l1s0_m" joint="l1s0_j"/>
    <motor name="l1s1_m" joint="l1s1_j"/>
    <motor name="l1s2_m" joint="l1s2_j"/>
    <motor name="l1s3_m" joint="l1s3_j"/>
    <motor name="l2s0_m" joint="l2s0_j"/>
    <motor name="l2s1_m" joint="l2s1_j"/>
    <motor name="l2s2_m" joint="l2s2_j"/>
    <motor name="l3s0_m" joint="l3s0_j"/>
    <motor name="l3s1_m" joint="l3s1_j"/>
    <motor name="l3s2_m" joint="l3s2_j"/>
  </actuator>
</mujoco>
