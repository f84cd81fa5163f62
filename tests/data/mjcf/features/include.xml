<!-- <include> of a file in a subdirectory that includes another file relative to itself. -->
<mujoco model="include">
  <include file="parts/common.xml"/>
  <worldbody>
    <body name="b" pos="0 0 1">
      <joint name="j" axis="0 1 0"/>
      <geom name="g" type="capsule" size="0.05" fromto="0 0 0 0.4 0 0" material="red"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j"/>
  </actuator>
</mujoco>
