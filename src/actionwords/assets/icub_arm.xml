<!--
  iCub upper body with the right arm built from the iKin right-arm DH chain
  (robotology icub-main, iKinFwd.cpp, iCubArm "right_v2"): H0 and links 0..9.

  Frames: the body "root" is the iCub root frame (x backward, y right, z up),
  standing with its waist 0.6 m above the floor and facing +x of the world
  (so world +y is the robot's left).  Torso (links 0-2) and wrist
  (links 7-9) are blocked at 0, as in iKin's iCubArm, so the hand keeps one
  shape.  Each joint body sits at DH frame i-1 with its hinge along local z;
  its child is placed by the constant part of the DH transform,
  Rz(offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i), so MuJoCo's joint angle equals
  iKin's q_i.  tests/test_world.py checks MuJoCo's forward kinematics against
  the DH chain in actionwords.world.kinematics.

  Joint limits are the iCub simulator's, in degrees.
  Collision: arm geoms (contype 2, conaffinity 1) collide with the table and
  the objects (contype 1) but not with each other or the torso.
-->
<mujoco model="icub_right_arm">
  <compiler angle="degree" autolimits="true"/>

  <default>
    <default class="icub">
      <joint type="hinge" axis="0 0 1" damping="0.2" armature="0.01" limited="true"/>
      <position kp="150" dampratio="1.0"/>
      <geom contype="2" conaffinity="1" condim="3" friction="0.8 0.02 0.001" rgba="0.92 0.92 0.90 1" density="800"/>
      <site group="4"/>
      <default class="shell">
        <geom contype="0" conaffinity="0" group="1" rgba="0.25 0.25 0.28 1" density="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="root" childclass="icub" pos="0 0 0.6" quat="0 0 0 1">
      <!-- torso and head: visual only; the root frame looks along -x -->
      <geom class="shell" name="waist" type="cylinder" size="0.07 0.04" pos="0 0 -0.02"/>
      <geom class="shell" name="chest" type="box" size="0.05 0.08 0.09" pos="0.01 0 0.12"/>
      <geom class="shell" name="neck" type="cylinder" size="0.02 0.04" pos="0 0 0.24"/>
      <geom class="shell" name="head" type="sphere" size="0.065" pos="-0.01 0 0.33" rgba="0.9 0.85 0.8 1"/>
      <geom class="shell" name="l_upper_arm" type="capsule" size="0.03" fromto="0.01 -0.11 0.17 0.01 -0.11 0.02"/>
      <site name="eye_center" pos="-0.05 0 0.34" size="0.01"/>

      <body name="r_shoulder_pitch_link" gravcomp="1" pos="0.0170686 0.00604723 0.1753" quat="0.092296 -0.092296 0.701057 -0.701057">
        <joint name="r_shoulder_pitch" range="-95 10"/>
        <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
        <body name="r_shoulder_roll_link" gravcomp="1" pos="0 0 -0.10774" quat="0.5 0.5 -0.5 -0.5">
          <joint name="r_shoulder_roll" range="0 160.8"/>
          <inertial pos="0 0 0" mass="0.2" diaginertia="1e-4 1e-4 1e-4"/>
          <geom class="shell" name="r_shoulder" type="sphere" size="0.035"/>
          <body name="r_upper_arm" gravcomp="1" pos="0 0 0" quat="0.5 -0.5 0.5 -0.5">
            <joint name="r_shoulder_yaw" range="-37 80"/>
            <geom name="r_upper_arm" type="capsule" size="0.026" fromto="0 0 -0.035 0 0 -0.15228"/>
            <body name="r_elbow_link" gravcomp="1" pos="0.00388229 0.0144889 -0.15228" quat="-0.430459 0.430459 -0.560986 0.560986">
              <joint name="r_elbow" range="15.5 106"/>
              <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
              <body name="r_forearm" gravcomp="1" pos="0.015 0 0" quat="0.707107 0.707107 0 0">
                <geom name="r_forearm" type="capsule" size="0.022" fromto="0 0 -0.02 0 0 -0.1413"/>
                <!-- hand: iKin end-effector frame (wrist blocked at 0); a flat palm and a pointing index finger -->
                <body name="r_hand" gravcomp="1" pos="0 -0.02598 -0.2038" quat="0.5 0.5 0.5 -0.5">
                  <geom name="r_palm" type="box" size="0.032 0.012 0.022" pos="-0.03 0 -0.013" rgba="0.85 0.78 0.72 1"/>
                  <geom name="r_index" type="capsule" size="0.009" fromto="0 0 0 0.0277 0 0.0115" rgba="0.85 0.78 0.72 1"/>
                  <site name="r_fingertip" pos="0.0277 0 0.0115" size="0.005" rgba="1 0 1 1"/>
                  <site name="r_touch" type="sphere" pos="0.022 0 0.009" size="0.02"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="icub" name="r_shoulder_pitch" joint="r_shoulder_pitch" inheritrange="1"/>
    <position class="icub" name="r_shoulder_roll" joint="r_shoulder_roll" inheritrange="1"/>
    <position class="icub" name="r_shoulder_yaw" joint="r_shoulder_yaw" inheritrange="1"/>
    <position class="icub" name="r_elbow" joint="r_elbow" inheritrange="1"/>
  </actuator>

  <sensor>
    <touch name="r_touch" site="r_touch"/>
  </sensor>
</mujoco>
