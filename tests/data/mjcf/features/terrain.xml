<!-- Height fields (RGB PNG whose green and blue channels differ from red, 16-bit grey PNG, inline
     elevation), a free body, contact exclusion, option settings and flags, sensors and a
     keyframe kept for the writer. -->
<mujoco model="terrain">
  <option timestep="0.004" density="1.2" viscosity="0.00002" wind="1 0 0" cone="elliptic" impratio="2" iterations="50" tolerance="1e-10" integrator="implicitfast">
    <flag contact="enable" gravity="enable" limit="enable" energy="enable"/>
  </option>
  <visual>
    <headlight ambient="0.3 0.3 0.3"/>
  </visual>
  <asset>
    <hfield name="ramp" size="2 1.5 0.5 0.1" file="ramp_rgb.png"/>
    <hfield name="grey" size="1 1 0.2 0.05" file="grey16.png"/>
    <hfield name="inline" size="1 1 0.3 0.1" nrow="2" ncol="3" elevation="0 1 2 3 4 5.5"/>
  </asset>
  <worldbody>
    <geom name="g_ramp" type="hfield" hfield="ramp" pos="0 0 0"/>
    <geom name="g_grey" type="hfield" hfield="grey" pos="5 0 0" euler="0 0 0.3"/>
    <geom name="g_inline" type="hfield" hfield="inline" pos="-5 0 0"/>
    <body name="ball" pos="0 0 2">
      <freejoint name="free"/>
      <geom name="ball_geom" size="0.1" friction="1 0.01 0.001" condim="6" priority="1" margin="0.002" gap="0.001" solmix="0.5" solimp="0.8 0.9 0.01"/>
      <site name="imu"/>
      <body name="tail" pos="0 0 -0.2">
        <joint name="tail_joint" axis="0 1 0" range="-0.5 0.5" frictionloss="0.1" margin="0.01" solreflimit="0.03 0.9" solimplimit="0.8 0.9 0.002"/>
        <geom name="tail_geom" type="capsule" size="0.02 0.1" pos="0 0 -0.1"/>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="ball" body2="tail"/>
  </contact>
  <actuator>
    <motor joint="tail_joint" gear="1 0 0 0 0 0" forcelimited="true" forcerange="-3 3"/>
  </actuator>
  <sensor>
    <gyro name="gyro" site="imu"/>
    <jointpos name="tail_pos" joint="tail_joint"/>
  </sensor>
  <keyframe>
    <key name="start" qpos="0 0 2 1 0 0 0 0.1"/>
  </keyframe>
</mujoco>
