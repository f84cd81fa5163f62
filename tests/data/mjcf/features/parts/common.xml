<!-- Included by include.xml (which is in the directory above); also loads on its own. -->
<mujoco>
  <default>
    <geom rgba="0.9 0.1 0.1 1"/>
  </default>
  <include file="materials.xml"/>
</mujoco>
