<!-- Frame specifications and geom shapes: euler (custom sequence), axisangle, xyaxes, zaxis,
     unnormalised quat, fromto on every shape that allows it, ball/slide/hinge joints with ref and
     springref in degrees, sites and cameras with orientations, a massless body welded to a
     body with mass. -->
<mujoco model="frames">
  <compiler angle="degree" eulerseq="zyX"/>
  <option timestep="0.005" gravity="0 0 -9.8"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <camera name="overview" pos="0 -4 2" euler="60 0 0"/>
    <body name="base" pos="0.1 0.2 1.5" euler="10 20 30">
      <joint name="slide_x" type="slide" axis="1 0.2 0" range="-1 1" ref="0.1" springref="0.2" stiffness="5"/>
      <joint name="hinge_y" type="hinge" axis="0 1 0" pos="0 0 0.1" ref="15" springref="-10" stiffness="2" damping="0.3"/>
      <geom name="box_ft" type="box" size="0.05 0.07" fromto="0 0 0 0.3 0.1 -0.2"/>
      <geom name="ell_ft" type="ellipsoid" size="0.04 0.06" fromto="0 0 0 -0.2 0.1 0.1"/>
      <geom name="cyl_ft" type="cylinder" size="0.03" fromto="0 0 0 0 0.3 0"/>
      <site name="s_ft" type="capsule" size="0.01" fromto="0 0 0 0.1 0.1 0.1"/>
      <site name="s_eul" pos="0.1 0 0" euler="0 90 0"/>
      <body name="arm" pos="0.3 0 0" axisangle="1 1 0 45">
        <joint name="ball" type="ball" range="0 60"/>
        <geom name="arm_geom" type="capsule" size="0.04 0.2" pos="0.2 0 0" quat="2 0 2 0"/>
        <body name="hand" pos="0.4 0 0" xyaxes="0 1 0 -1 0 0.2">
          <joint name="wrist" axis="0 0 1" range="-90 45"/>
          <geom name="hand_geom" type="cylinder" size="0.03 0.05" zaxis="1 1 1"/>
          <body name="ghost" pos="0.1 0 0">
            <joint name="finger" type="slide" axis="0 0 1" range="0 0.05"/>
            <body name="fingertip" pos="0 0 0.05" zaxis="0 0 -1">
              <geom name="tip" type="sphere" size="0.02"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m_slide" joint="slide_x" gear="10" ctrlrange="-1 1"/>
    <motor name="m_hinge" joint="hinge_y" gear="5" ctrlrange="-2 2" forcerange="-8 8"/>
    <motor name="m_wrist" joint="wrist" gear="2"/>
    <general name="g_finger" joint="finger" gear="3" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
