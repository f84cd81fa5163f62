<!-- Transform2Act "Gap Crosser" starting robot: the hopper's 2-body stick (identical to
     hopper.xml) on T2A's gap terrain. T2A builds the terrain from a PNG height field
     (gap_terrain.png, two copies at x = 17 and x = 49); here it is written as boxes: 30 platforms
     with tops at z = 0.5 between ~1 m gaps whose floors are at z = -1.5, over x in [-15, 81],
     4 m wide in y (the robot is planar). The
     platform edges are where the height field crosses half height (see docs/tasks.md). The gap
     task replaces every world geom of a robot file with exactly these boxes. Angles in radians. -->
<mujoco model="gap">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="1" condim="1" margin="0.001" solimp="0.8 0.8 0.01 0.5 2" solref="0.02 1" rgba="0.98 0.54 0.56 1"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
    <default class="terrain">
      <geom condim="3" rgba="0.8 0.9 0.8 1"/>
    </default>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 1.3" dir="0 0 -1" directional="true" diffuse="1 1 1" specular="0.1 0.1 0.1"/>
    <geom class="terrain" name="gap_floor0" type="box" pos="-14.58395 0 -1.55" size="0.41605 2 0.05"/>
    <geom class="terrain" name="platform0" type="box" pos="-13.0573 0 -0.5" size="1.1106 2 1"/>
    <geom class="terrain" name="gap_floor1" type="box" pos="-11.4463 0 -1.55" size="0.5004 2 0.05"/>
    <geom class="terrain" name="platform1" type="box" pos="-9.83535 0 -0.5" size="1.11055 2 1"/>
    <geom class="terrain" name="gap_floor2" type="box" pos="-8.2313 0 -1.55" size="0.4935 2 0.05"/>
    <geom class="terrain" name="platform2" type="box" pos="-6.6198 0 -0.5" size="1.118 2 1"/>
    <geom class="terrain" name="gap_floor3" type="box" pos="-5.022 0 -1.55" size="0.4798 2 0.05"/>
    <geom class="terrain" name="platform3" type="box" pos="-3.41025 0 -0.5" size="1.13195 2 1"/>
    <geom class="terrain" name="gap_floor4" type="box" pos="-1.8061 0 -1.55" size="0.4722 2 0.05"/>
    <geom class="terrain" name="platform4" type="box" pos="-0.19755 0 -0.5" size="1.13635 2 1"/>
    <geom class="terrain" name="gap_floor5" type="box" pos="1.41185 0 -1.55" size="0.47305 2 0.05"/>
    <geom class="terrain" name="platform5" type="box" pos="3.01455 0 -0.5" size="1.12965 2 1"/>
    <geom class="terrain" name="gap_floor6" type="box" pos="4.6266 0 -1.55" size="0.4824 2 0.05"/>
    <geom class="terrain" name="platform6" type="box" pos="6.22465 0 -0.5" size="1.11565 2 1"/>
    <geom class="terrain" name="gap_floor7" type="box" pos="7.83565 0 -1.55" size="0.49535 2 0.05"/>
    <geom class="terrain" name="platform7" type="box" pos="9.4414 0 -0.5" size="1.1104 2 1"/>
    <geom class="terrain" name="gap_floor8" type="box" pos="11.0525 0 -1.55" size="0.5007 2 0.05"/>
    <geom class="terrain" name="platform8" type="box" pos="12.6636 0 -0.5" size="1.1104 2 1"/>
    <geom class="terrain" name="gap_floor9" type="box" pos="14.27095 0 -1.55" size="0.49695 2 0.05"/>
    <geom class="terrain" name="platform9" type="box" pos="15.88215 0 -0.5" size="1.11425 2 1"/>
    <geom class="terrain" name="gap_floor10" type="box" pos="17.41425 0 -1.55" size="0.41785 2 0.05"/>
    <geom class="terrain" name="platform10" type="box" pos="19.02665 0 -0.5" size="1.19455 2 1"/>
    <geom class="terrain" name="gap_floor11" type="box" pos="20.63765 0 -1.55" size="0.41645 2 0.05"/>
    <geom class="terrain" name="platform11" type="box" pos="22.2475 0 -0.5" size="1.1934 2 1"/>
    <geom class="terrain" name="gap_floor12" type="box" pos="23.85155 0 -1.55" size="0.41065 2 0.05"/>
    <geom class="terrain" name="platform12" type="box" pos="25.4547 0 -0.5" size="1.1925 2 1"/>
    <geom class="terrain" name="gap_floor13" type="box" pos="27.0525 0 -1.55" size="0.4053 2 0.05"/>
    <geom class="terrain" name="platform13" type="box" pos="28.6503 0 -0.5" size="1.1925 2 1"/>
    <geom class="terrain" name="gap_floor14" type="box" pos="30.25445 0 -1.55" size="0.41165 2 0.05"/>
    <geom class="terrain" name="platform14" type="box" pos="31.8592 0 -0.5" size="1.1931 2 1"/>
    <geom class="terrain" name="gap_floor15" type="box" pos="33.4686 0 -1.55" size="0.4163 2 0.05"/>
    <geom class="terrain" name="platform15" type="box" pos="35.07945 0 -0.5" size="1.19455 2 1"/>
    <geom class="terrain" name="gap_floor16" type="box" pos="36.6915 0 -1.55" size="0.4175 2 0.05"/>
    <geom class="terrain" name="platform16" type="box" pos="38.3019 0 -0.5" size="1.1929 2 1"/>
    <geom class="terrain" name="gap_floor17" type="box" pos="39.9129 0 -1.55" size="0.4181 2 0.05"/>
    <geom class="terrain" name="platform17" type="box" pos="41.5255 0 -0.5" size="1.1945 2 1"/>
    <geom class="terrain" name="gap_floor18" type="box" pos="43.1366 0 -1.55" size="0.4166 2 0.05"/>
    <geom class="terrain" name="platform18" type="box" pos="44.747 0 -0.5" size="1.1938 2 1"/>
    <geom class="terrain" name="gap_floor19" type="box" pos="46.35435 0 -1.55" size="0.41355 2 0.05"/>
    <geom class="terrain" name="platform19" type="box" pos="47.8842 0 -0.5" size="1.1163 2 1"/>
    <geom class="terrain" name="gap_floor20" type="box" pos="49.48255 0 -1.55" size="0.48205 2 0.05"/>
    <geom class="terrain" name="platform20" type="box" pos="51.0929 0 -0.5" size="1.1283 2 1"/>
    <geom class="terrain" name="gap_floor21" type="box" pos="52.6943 0 -1.55" size="0.4731 2 0.05"/>
    <geom class="terrain" name="platform21" type="box" pos="54.30415 0 -0.5" size="1.13675 2 1"/>
    <geom class="terrain" name="gap_floor22" type="box" pos="55.91255 0 -1.55" size="0.47165 2 0.05"/>
    <geom class="terrain" name="platform22" type="box" pos="57.5157 0 -0.5" size="1.1315 2 1"/>
    <geom class="terrain" name="gap_floor23" type="box" pos="59.1273 0 -1.55" size="0.4801 2 0.05"/>
    <geom class="terrain" name="platform23" type="box" pos="60.7251 0 -0.5" size="1.1177 2 1"/>
    <geom class="terrain" name="gap_floor24" type="box" pos="62.33705 0 -1.55" size="0.49425 2 0.05"/>
    <geom class="terrain" name="platform24" type="box" pos="63.9418 0 -0.5" size="1.1105 2 1"/>
    <geom class="terrain" name="gap_floor25" type="box" pos="65.55265 0 -1.55" size="0.50035 2 0.05"/>
    <geom class="terrain" name="platform25" type="box" pos="67.1635 0 -0.5" size="1.1105 2 1"/>
    <geom class="terrain" name="gap_floor26" type="box" pos="68.7726 0 -1.55" size="0.4986 2 0.05"/>
    <geom class="terrain" name="platform26" type="box" pos="70.383 0 -0.5" size="1.1118 2 1"/>
    <geom class="terrain" name="gap_floor27" type="box" pos="71.98325 0 -1.55" size="0.48845 2 0.05"/>
    <geom class="terrain" name="platform27" type="box" pos="73.59585 0 -0.5" size="1.12415 2 1"/>
    <geom class="terrain" name="gap_floor28" type="box" pos="75.19515 0 -1.55" size="0.47515 2 0.05"/>
    <geom class="terrain" name="platform28" type="box" pos="76.80555 0 -0.5" size="1.13525 2 1"/>
    <geom class="terrain" name="gap_floor29" type="box" pos="78.4128 0 -1.55" size="0.472 2 0.05"/>
    <geom class="terrain" name="platform29" type="box" pos="79.9424 0 -0.5" size="1.0576 2 1"/>
    <body name="0" pos="0 0 1.25">
      <joint name="rootx" type="slide" axis="1 0 0" limited="false" armature="0" damping="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" ref="1.25" limited="false" armature="0" damping="0"/>
      <joint name="0_joint" type="hinge" axis="0 1 0" limited="false" armature="0" damping="0"/>
      <geom name="0_geom" type="capsule" fromto="0 0 0.2 0 0 -0.2" size="0.05" friction="0.9 0.005 0.0001"/>
      <body name="1" pos="0 0 -0.2">
        <joint name="1_joint" type="hinge" axis="0 -1 0" range="-6.283185 6.283185"/>
        <geom name="1_geom" type="capsule" fromto="0 0 0 0 0 -0.45" size="0.05" friction="2 0.005 0.0001"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="1_joint" joint="1_joint" gear="200"/>
  </actuator>
</mujoco>
