<!--
  The table scene: the iCub of icub_arm.xml, a table at about waist height,
  three slots (left, middle, right, from the robot's view) and three free-body
  objects (block, cylinder, ball).  Which object stands in which slot, and its
  colour, are set at run time by actionwords.world (36 scenes); the positions
  written here are the slots of the "home" keyframe.

  World frame: x forward from the robot, y to the robot's left, z up.
  Table top at z = 0.55 (5 cm below the iCub root); slots at x = 0.25,
  y = +0.03 / -0.09 / -0.21 (inside the right arm's reach, see docs/world.md).
-->
<mujoco model="icub_table_scene">
  <include file="icub_arm.xml"/>

  <option timestep="0.005" integrator="implicitfast" cone="elliptic" impratio="2"/>

  <visual>
    <global offwidth="1280" offheight="960"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0 0 0"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.55 0.55 0.55" rgb2="0.45 0.45 0.45" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
    <material name="table" rgba="0.72 0.62 0.48 1"/>
  </asset>

  <default>
    <default class="object">
      <geom contype="1" conaffinity="1" condim="4" friction="0.5 0.01 0.001" density="1000"/>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0.3 0 1.8" dir="0 0 -1" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="2 2 0.05" material="floor" contype="1" conaffinity="1"/>

    <body name="table" pos="0.30 -0.09 0.0">
      <geom name="table_top" type="box" size="0.22 0.30 0.02" pos="0 0 0.53" material="table" contype="1" conaffinity="1" friction="0.4 0.01 0.001"/>
      <geom name="table_leg" type="box" size="0.04 0.04 0.255" pos="0 0 0.255" material="table" contype="0" conaffinity="0"/>
    </body>

    <site name="slot_left" pos="0.25 0.03 0.55" size="0.004" group="4"/>
    <site name="slot_middle" pos="0.25 -0.09 0.55" size="0.004" group="4"/>
    <site name="slot_right" pos="0.25 -0.21 0.55" size="0.004" group="4"/>

    <body name="block" pos="0.25 0.03 0.575">
      <freejoint name="block"/>
      <geom name="block" class="object" type="box" size="0.025 0.025 0.025" rgba="0.85 0.1 0.1 1"/>
    </body>
    <body name="cylinder" pos="0.25 -0.09 0.578">
      <freejoint name="cylinder"/>
      <geom name="cylinder" class="object" type="cylinder" size="0.025 0.028" rgba="0.1 0.7 0.15 1"/>
    </body>
    <body name="ball" pos="0.25 -0.21 0.578">
      <freejoint name="ball"/>
      <geom name="ball" class="object" type="sphere" size="0.028" condim="6" friction="0.5 0.05 0.05" density="1000" rgba="0.1 0.2 0.85 1"/>
    </body>

    <!-- one iCub eye (the left one), in the head, looking down at the table -->
    <camera name="eye" pos="0.06 0.034 0.94" xyaxes="-0.1332 -0.9575 0.2559 0.8870 0 0.4617" fovy="17"/>
    <!-- viewpoints for videos and figures -->
    <camera name="side" pos="0.25 -0.85 0.85" xyaxes="1 0 0 0 0.35 0.94" fovy="45"/>
    <camera name="overview" pos="0.85 -0.55 1.05" xyaxes="0.55 0.83 0 -0.45 0.3 0.84" fovy="45"/>
    <!-- over the robot's right shoulder, looking down at the table: the robot's left is the viewer's left (act videos) -->
    <camera name="shoulder" pos="-0.04 -0.26 1.32" xyaxes="0.4258 -0.9048 0.0000 0.8132 0.3827 0.4386" fovy="34"/>
    <camera name="top" pos="0.2 -0.09 1.5" xyaxes="0 -1 0 1 0 0" fovy="35"/>
  </worldbody>

  <keyframe>
    <key name="home"
         qpos="-0.5236 0.5236 0.3491 0.8727
               0.25 0.03 0.575 1 0 0 0
               0.25 -0.09 0.578 1 0 0 0
               0.25 -0.21 0.578 1 0 0 0"
         ctrl="-0.5236 0.5236 0.3491 0.8727"/>
  </keyframe>
</mujoco>
