<!-- The arm alone on a floor (for checking the robot model by itself). -->
<mujoco model="protoact_arm_scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <include file="arm.xml"/>
  <visual><quality shadowsize="0"/></visual>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="2 2 0.05" contype="1" conaffinity="3"/>
  </worldbody>
</mujoco>
