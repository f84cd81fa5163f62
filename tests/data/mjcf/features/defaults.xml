<!-- Default classes: nested inheritance, childclass, explicit class, partial vectors merged entry
     by entry (size, friction, solref, gear), shared actuator defaults, autolimits off. -->
<mujoco model="defaults">
  <compiler angle="radian" autolimits="false"/>
  <default class="main">
    <geom friction="0.8 0.01" rgba="0.2 0.4 0.6 1" density="800"/>
    <joint damping="0.5" armature="0.02"/>
    <motor ctrllimited="true" ctrlrange="-1 1" gear="50"/>
    <default class="limb">
      <geom type="capsule" size="0.04 0.3 0.9" friction="0.6" solref="0.01"/>
      <joint limited="true" range="-1 1" damping="1.5"/>
      <default class="thin">
        <geom size="0.02" condim="1"/>
        <motor gear="20 0 0 0 0 1"/>
      </default>
    </default>
    <default class="torso">
      <geom type="box" size="0.2 0.1 0.05" density="300"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.5" condim="3"/>
    <body name="torso" pos="0 0 1" childclass="torso">
      <freejoint name="root"/>
      <geom name="torso_geom"/>
      <geom name="head" class="limb" type="sphere" size="0.08" pos="0.25 0 0"/>
      <body name="leg" pos="-0.2 0 0" childclass="limb">
        <joint name="hip" axis="0 1 0"/>
        <geom name="leg_geom" fromto="0 0 0 0 0 -0.4"/>
        <body name="shin" pos="0 0 -0.4" childclass="thin">
          <joint name="knee" axis="0 1 0" range="-2 0"/>
          <geom name="shin_geom" fromto="0 0 0 0 0 -0.35"/>
          <geom name="toe" type="box" class="torso" size="0.05" pos="0.05 0 -0.35"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="hip" joint="hip"/>
    <motor name="knee" joint="knee" class="thin"/>
  </actuator>
</mujoco>
