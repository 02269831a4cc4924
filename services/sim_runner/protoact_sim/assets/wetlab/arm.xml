<!-- ProtoAct lab arm: a 6-DOF articulated arm (yaw, shoulder, elbow, forearm roll, wrist pitch,
     flange roll) with a two-finger parallel-jaw gripper. Joint position actuators throughout;
     the end-effector controller (damped least squares) works on site "tcp". -->
<mujoco model="protoact_arm">
  <default>
    <default class="arm">
      <joint armature="0.05" damping="1.0" frictionloss="0.0"/>
      <position kp="600" dampratio="1" forcerange="-150 150"/>
      <geom type="capsule" contype="2" conaffinity="0" condim="3" rgba="0.82 0.84 0.88 1" density="800"/>
      <default class="finger">
        <joint type="slide" armature="0.01" damping="2" range="0 0.045"/>
        <position kp="800" dampratio="1" forcerange="-12 12" ctrlrange="0 0.045"/>
        <geom type="box" condim="4" friction="1.6 0.02 0.001" solimp="0.95 0.99 0.001" solref="0.004 1"
              rgba="0.15 0.15 0.17 1" mass="0.04"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="arm_base" pos="0 0 0" childclass="arm">
      <geom type="cylinder" size="0.07 0.025" pos="0 0 0.025" rgba="0.25 0.27 0.3 1"/>
      <body name="link1" pos="0 0 0.05" gravcomp="1">
        <joint name="j1" axis="0 0 1" range="-3.1 3.1"/>
        <geom fromto="0 0 0 0 0 0.12" size="0.045"/>
        <body name="link2" pos="0 0 0.12" gravcomp="1">
          <joint name="j2" axis="0 1 0" range="-2.0 2.0"/>
          <geom fromto="0 0 0 0 0 0.42" size="0.035"/>
          <body name="link3" pos="0 0 0.42" gravcomp="1">
            <joint name="j3" axis="0 1 0" range="-2.7 2.7"/>
            <geom fromto="0 0 0 0 0 0.20" size="0.03"/>
            <body name="link4" pos="0 0 0.20" gravcomp="1">
              <joint name="j4" axis="0 0 1" range="-3.1 3.1"/>
              <geom fromto="0 0 0 0 0 0.20" size="0.027"/>
              <body name="link5" pos="0 0 0.20" gravcomp="1">
                <joint name="j5" axis="0 1 0" range="-2.3 2.3"/>
                <geom fromto="0 -0.02 0 0 0.02 0" size="0.025"/>
                <body name="hand" pos="0 0 0.06" gravcomp="1">
                  <joint name="j6" axis="0 0 1" range="-3.1 3.1"/>
                  <geom type="cylinder" size="0.025 0.015" pos="0 0 -0.02"/>
                  <geom type="box" size="0.02 0.06 0.012" pos="0 0 0.005" rgba="0.3 0.32 0.36 1"/>
                  <camera name="wrist" pos="-0.045 0 0.0" euler="0 3.14159 1.5708" fovy="80"/>
                  <site name="tcp" pos="0 0 0.085" size="0.006" rgba="1 0 0 0.5" group="4"/>
                  <body name="finger_left" pos="0 0 0.017" gravcomp="1">
                    <joint name="finger_left" class="finger" axis="0 -1 0"/>
                    <geom class="finger" size="0.008 0.004 0.025" pos="0 0.054 0.035"/>
                    <geom name="pad_left" class="finger" size="0.012 0.004 0.02" pos="0 0.052 0.068"/>
                  </body>
                  <body name="finger_right" pos="0 0 0.017" gravcomp="1">
                    <joint name="finger_right" class="finger" axis="0 1 0"/>
                    <geom class="finger" size="0.008 0.004 0.025" pos="0 -0.054 0.035"/>
                    <geom name="pad_right" class="finger" size="0.012 0.004 0.02" pos="0 -0.052 0.068"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="a1" class="arm" joint="j1" ctrlrange="-3.1 3.1"/>
    <position name="a2" class="arm" joint="j2" ctrlrange="-2.0 2.0"/>
    <position name="a3" class="arm" joint="j3" ctrlrange="-2.7 2.7"/>
    <position name="a4" class="arm" joint="j4" ctrlrange="-3.1 3.1" kp="300"/>
    <position name="a5" class="arm" joint="j5" ctrlrange="-2.3 2.3" kp="300"/>
    <position name="a6" class="arm" joint="j6" ctrlrange="-3.1 3.1" kp="200"/>
    <position name="grip_left" class="finger" joint="finger_left"/>
    <position name="grip_right" class="finger" joint="finger_right"/>
  </actuator>
</mujoco>
