<!-- Included by common.xml, relative to it. -->
<mujoco>
  <asset>
    <material name="red" rgba="1 0 0 1"/>
  </asset>
</mujoco>
