<!-- ProtoAct wet-lab scene: the arm on a bench with a tube rack, a centrifuge and an incubator.
     Laid out as in MuJoCo Menagerie: this file includes the robot and the assets. -->
<mujoco model="protoact_wetlab_scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <size memory="20M"/>

  <include file="arm.xml"/>
  <include file="lab.xml"/>

  <statistic center="0.4 0 0.2" extent="1.0"/>
  <visual>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <quality shadowsize="0"/>
    <global offwidth="640" offheight="480"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="flat" rgb1="0.85 0.88 0.9" rgb2="0.85 0.88 0.9" width="16" height="16"/>
    <texture name="floor" type="2d" builtin="flat" rgb1="0.45 0.45 0.48" width="16" height="16"/>
    <material name="floor" texture="floor" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="ceiling" pos="0.3 0 2.0" dir="0 0 -1" directional="true" castshadow="false" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="3 3 0.05" pos="0 0 -0.8" material="floor" contype="1" conaffinity="3"/>
    <camera name="front" pos="0.05 -0.60 0.85" mode="targetbody" target="view_target" fovy="58"/>
  </worldbody>

  <keyframe>
    <key name="home" qpos="0 -0.3 2.0 0 1.4 0 0 0
                            0.40 0.30 0.05 1 0 0 0
                            0
                            0
                            0.285
                            0.62 0.02 0.0975 1 0 0 0
                            0.24 0.28 0.123 1 0 0 0
                            0.31 0.18 0.05 1 0 0 0"
         ctrl="0 -0.3 2.0 0 1.4 0 0 0 0"/>
  </keyframe>
</mujoco>
