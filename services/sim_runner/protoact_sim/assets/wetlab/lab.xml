<!-- ProtoAct wet-lab furniture and labware: bench, tube rack with a 15 mL tube, centrifuge with a
     hinged lid and handle, incubator with a sliding door and a shelf, petri dish, a pipette on its
     stand, a waste container, a reagent reservoir and a second tube in its own rack.
     Static furniture has contype=1 conaffinity=3 so it collides with labware and with the arm
     (contype=2) but the arm never collides with itself. Poses are randomised by the tasks. -->
<mujoco model="protoact_lab">
  <default>
    <default class="lab">
      <geom contype="1" conaffinity="3" condim="3" friction="1 0.01 0.001"/>
      <default class="labware">
        <geom condim="4" friction="1.2 0.02 0.001" solimp="0.95 0.99 0.001" solref="0.004 1"/>
      </default>
    </default>
  </default>

  <asset>
    <texture name="benchtop" type="2d" builtin="checker" rgb1="0.78 0.78 0.76" rgb2="0.72 0.72 0.7"
             width="256" height="256"/>
    <material name="benchtop" texture="benchtop" texrepeat="6 6" reflectance="0"/>
    <material name="steel" rgba="0.7 0.72 0.75 1" reflectance="0"/>
    <material name="white_plastic" rgba="0.93 0.93 0.9 1" reflectance="0"/>
    <material name="blue_plastic" rgba="0.2 0.45 0.85 1" reflectance="0"/>
    <material name="tube" rgba="0.95 0.6 0.15 1" reflectance="0"/>
    <material name="dish" rgba="0.55 0.85 0.95 1" reflectance="0"/>
    <material name="lid" rgba="0.35 0.38 0.45 1" reflectance="0"/>
  </asset>

  <worldbody>
    <!-- bench: top surface at z = 0 -->
    <body name="bench" childclass="lab">
      <geom name="bench_top" type="box" size="0.9 0.7 0.03" pos="0.3 0 -0.03" material="benchtop"/>
      <geom type="box" size="0.03 0.03 0.37" pos="-0.55 -0.65 -0.43" material="steel"/>
      <geom type="box" size="0.03 0.03 0.37" pos="-0.55 0.65 -0.43" material="steel"/>
      <geom type="box" size="0.03 0.03 0.37" pos="1.15 -0.65 -0.43" material="steel"/>
      <geom type="box" size="0.03 0.03 0.37" pos="1.15 0.65 -0.43" material="steel"/>
    </body>

    <!-- tube rack: one slot (inner half width 12 mm), 60 mm tall -->
    <body name="tube_rack" pos="0.40 0.30 0" childclass="lab">
      <geom type="box" size="0.04 0.04 0.0025" pos="0 0 0.0025" material="blue_plastic"/>
      <geom type="box" size="0.04 0.014 0.03" pos="0 0.026 0.03" material="blue_plastic"/>
      <geom type="box" size="0.04 0.014 0.03" pos="0 -0.026 0.03" material="blue_plastic"/>
      <geom type="box" size="0.014 0.012 0.03" pos="0.026 0 0.03" material="blue_plastic"/>
      <geom type="box" size="0.014 0.012 0.03" pos="-0.026 0 0.03" material="blue_plastic"/>
      <site name="rack_slot" pos="0 0 0.005" size="0.005" group="4"/>
    </body>

    <!-- 15 mL conical tube (17 mm x 120 mm) -->
    <body name="tube" pos="0.40 0.30 0.05" childclass="labware">
      <freejoint name="tube"/>
      <geom name="tube_body" type="cylinder" size="0.0085 0.05" pos="0 0 0.005" material="tube" mass="0.015"/>
      <geom name="tube_cap" type="cylinder" size="0.009 0.006" pos="0 0 0.055" material="blue_plastic" mass="0.002"/>
    </body>

    <!-- centrifuge: a hollow housing (floor and four walls, top at 0.13) with a rotor inside
         (a hinge about z driven by a velocity actuator; one tube slot at its centre), a lid
         hinged at the back edge with a handle bar in front, and a console on the -y side with
         a start button and a status light (grey idle, green running) -->
    <body name="centrifuge" pos="0.40 -0.25 0" childclass="lab">
      <geom name="centrifuge_base" type="box" size="0.09 0.09 0.005" pos="0 0 0.005" material="white_plastic"/>
      <geom name="centrifuge_front" type="box" size="0.005 0.09 0.06" pos="-0.085 0 0.07" material="white_plastic"/>
      <geom type="box" size="0.005 0.09 0.06" pos="0.085 0 0.07" material="white_plastic"/>
      <geom type="box" size="0.08 0.005 0.06" pos="0 0.085 0.07" material="white_plastic"/>
      <geom type="box" size="0.08 0.005 0.06" pos="0 -0.085 0.07" material="white_plastic"/>
      <geom name="centrifuge_console" type="box" size="0.06 0.015 0.05" pos="0 -0.105 0.05" material="white_plastic"/>
      <geom name="centrifuge_button" type="box" size="0.012 0.008 0.003" pos="0.025 -0.105 0.103" rgba="0.8 0.15 0.1 1"/>
      <geom name="centrifuge_light" type="box" size="0.008 0.006 0.002" pos="-0.03 -0.105 0.102" rgba="0.35 0.35 0.35 1"
            contype="0" conaffinity="0"/>
      <body name="rotor" pos="0 0 0.01">
        <joint name="rotor" type="hinge" axis="0 0 1" damping="0.001" armature="0.001"/>
        <geom name="rotor_hub" type="cylinder" size="0.06 0.002" pos="0 0 0.002" rgba="0.2 0.2 0.2 1" mass="0.2"/>
        <geom type="box" size="0.02 0.006 0.025" pos="0 0.018 0.029" rgba="0.3 0.3 0.32 1" mass="0.02"/>
        <geom type="box" size="0.02 0.006 0.025" pos="0 -0.018 0.029" rgba="0.3 0.3 0.32 1" mass="0.02"/>
        <geom type="box" size="0.006 0.012 0.025" pos="0.018 0 0.029" rgba="0.3 0.3 0.32 1" mass="0.02"/>
        <geom type="box" size="0.006 0.012 0.025" pos="-0.018 0 0.029" rgba="0.3 0.3 0.32 1" mass="0.02"/>
        <geom name="rotor_arm" type="box" size="0.055 0.006 0.003" pos="0 0 0.006" rgba="0.85 0.7 0.2 1" mass="0.02"
              contype="0" conaffinity="0"/>
        <site name="rotor_slot" pos="0 0 0.004" size="0.005" group="4"/>
      </body>
      <body name="centrifuge_lid" pos="0.09 0 0.13">
        <joint name="lid_hinge" type="hinge" axis="0 1 0" range="0 1.745" damping="0.03" armature="0.002"/>
        <geom name="lid" type="box" size="0.09 0.09 0.008" pos="-0.09 0 0.008" material="lid" mass="0.25"/>
        <geom type="box" size="0.03 0.005 0.004" pos="-0.205 0.045 0.012" material="lid" mass="0.01"/>
        <geom type="box" size="0.03 0.005 0.004" pos="-0.205 -0.045 0.012" material="lid" mass="0.01"/>
        <geom name="lid_handle" type="cylinder" size="0.007 0.05" pos="-0.235 0 0.012" euler="1.5708 0 0"
              material="steel" mass="0.02"/>
        <site name="lid_handle" pos="-0.235 0 0.012" size="0.005" group="4"/>
      </body>
    </body>

    <!-- incubator: open-front box facing the robot (-x), shelf inside, a door sliding along y in
         front of the opening (0 closed, 0.285 m open: it then stands beside the incubator's +y
         side; a hinged door's swing would cross the tube rack), with a handle bar -->
    <body name="incubator" pos="0.64 0.02 0" childclass="lab">
      <geom type="box" size="0.12 0.14 0.005" pos="0 0 0.005" material="white_plastic"/>
      <geom type="box" size="0.12 0.14 0.005" pos="0 0 0.475" material="white_plastic"/>
      <geom type="box" size="0.005 0.14 0.24" pos="0.115 0 0.24" material="white_plastic"/>
      <geom type="box" size="0.12 0.005 0.24" pos="0 0.135 0.24" material="white_plastic"/>
      <geom type="box" size="0.12 0.005 0.24" pos="0 -0.135 0.24" material="white_plastic"/>
      <geom name="incubator_shelf" type="box" size="0.11 0.13 0.005" pos="0 0 0.085" material="steel"/>
      <site name="shelf_center" pos="-0.02 0 0.09" size="0.005" group="4"/>
      <geom name="incubator_button" type="box" size="0.012 0.012 0.003" pos="-0.07 -0.08 0.483" rgba="0.8 0.15 0.1 1"/>
      <geom name="incubator_light" type="box" size="0.008 0.008 0.002" pos="-0.07 -0.03 0.482" rgba="0.35 0.35 0.35 1"
            contype="0" conaffinity="0"/>
      <body name="incubator_door" pos="-0.127 0 0.24">
        <joint name="door_slide" type="slide" axis="0 1 0" range="0 0.285" damping="3" frictionloss="0.3" armature="0.05"/>
        <geom name="door" type="box" size="0.005 0.14 0.23" pos="0 0 0.005" material="white_plastic" mass="1.0"/>
        <geom type="box" size="0.022 0.004 0.004" pos="-0.027 -0.11 0.045" material="steel" mass="0.005"/>
        <geom type="box" size="0.022 0.004 0.004" pos="-0.027 -0.11 -0.045" material="steel" mass="0.005"/>
        <geom name="door_handle" type="capsule" fromto="-0.05 -0.11 -0.05 -0.05 -0.11 0.05" size="0.008" material="steel" mass="0.02"/>
        <site name="door_handle" pos="-0.05 -0.11 0" size="0.005" group="4"/>
      </body>
    </body>

    <!-- 60 mm petri dish -->
    <body name="dish" pos="0.62 0.02 0.0975" childclass="labware">
      <freejoint name="dish"/>
      <geom name="dish_body" type="cylinder" size="0.03 0.0075" material="dish" mass="0.03"/>
    </body>

    <!-- pipetting: a stand holding a pipette upright (its collar rests on the stand's walls, the
         lower barrel and tip hang in the slot), a waste container and a reagent reservoir (open
         boxes, inner half width 30 mm, rim 65 mm). The tip is visual only (no contacts): the
         program runner reads the tip site's position to decide which container it is in. -->
    <body name="pipette_stand" pos="0.24 0.28 0" childclass="lab">
      <geom type="box" size="0.03 0.03 0.0025" pos="0 0 0.0025" material="steel"/>
      <geom type="box" size="0.03 0.009 0.0425" pos="0 0.021 0.0475" material="steel"/>
      <geom type="box" size="0.03 0.009 0.0425" pos="0 -0.021 0.0475" material="steel"/>
      <geom type="box" size="0.009 0.012 0.0425" pos="0.021 0 0.0475" material="steel"/>
      <geom type="box" size="0.009 0.012 0.0425" pos="-0.021 0 0.0475" material="steel"/>
      <site name="pipette_slot" pos="0 0 0.09" size="0.005" group="4"/>
    </body>
    <body name="pipette" pos="0.24 0.28 0.123" childclass="labware">
      <freejoint name="pipette"/>
      <geom name="pipette_barrel" type="cylinder" size="0.0085 0.03" pos="0 0 0" material="white_plastic" mass="0.015"/>
      <geom name="pipette_plunger" type="cylinder" size="0.005 0.0075" pos="0 0 0.0375" material="blue_plastic" mass="0.002"/>
      <geom name="pipette_collar" type="cylinder" size="0.016 0.003" pos="0 0 -0.03" material="blue_plastic" mass="0.003"/>
      <geom name="pipette_nose" type="cylinder" size="0.006 0.015" pos="0 0 -0.048" material="white_plastic" mass="0.002"/>
      <geom name="pipette_tip" type="cylinder" size="0.002 0.0225" pos="0 0 -0.0855" rgba="0.9 0.9 0.6 0.8"
            contype="0" conaffinity="0" mass="0.0005"/>
      <site name="pipette_tip" pos="0 0 -0.108" size="0.002" group="4"/>
    </body>
    <body name="waste" pos="0.22 -0.10 0" childclass="lab">
      <geom type="box" size="0.035 0.035 0.0025" pos="0 0 0.0025" rgba="0.55 0.2 0.2 1"/>
      <geom type="box" size="0.035 0.0025 0.03" pos="0 0.0325 0.035" rgba="0.55 0.2 0.2 1"/>
      <geom type="box" size="0.035 0.0025 0.03" pos="0 -0.0325 0.035" rgba="0.55 0.2 0.2 1"/>
      <geom type="box" size="0.0025 0.03 0.03" pos="0.0325 0 0.035" rgba="0.55 0.2 0.2 1"/>
      <geom type="box" size="0.0025 0.03 0.03" pos="-0.0325 0 0.035" rgba="0.55 0.2 0.2 1"/>
      <site name="waste_opening" pos="0 0 0.065" size="0.005" group="4"/>
    </body>
    <body name="reservoir" pos="0.22 0.14 0" childclass="lab">
      <geom type="box" size="0.035 0.035 0.0025" pos="0 0 0.0025" rgba="0.3 0.6 0.4 1"/>
      <geom type="box" size="0.035 0.0025 0.03" pos="0 0.0325 0.035" rgba="0.3 0.6 0.4 1"/>
      <geom type="box" size="0.035 0.0025 0.03" pos="0 -0.0325 0.035" rgba="0.3 0.6 0.4 1"/>
      <geom type="box" size="0.0025 0.03 0.03" pos="0.0325 0 0.035" rgba="0.3 0.6 0.4 1"/>
      <geom type="box" size="0.0025 0.03 0.03" pos="-0.0325 0 0.035" rgba="0.3 0.6 0.4 1"/>
      <site name="reservoir_opening" pos="0 0 0.065" size="0.005" group="4"/>
    </body>

    <!-- a second 15 mL tube in its own rack (for programs that name a second tube; pipetting only) -->
    <body name="tube_rack_b" pos="0.31 0.18 0" childclass="lab">
      <geom type="box" size="0.04 0.04 0.0025" pos="0 0 0.0025" material="blue_plastic"/>
      <geom type="box" size="0.04 0.014 0.03" pos="0 0.026 0.03" material="blue_plastic"/>
      <geom type="box" size="0.04 0.014 0.03" pos="0 -0.026 0.03" material="blue_plastic"/>
      <geom type="box" size="0.014 0.012 0.03" pos="0.026 0 0.03" material="blue_plastic"/>
      <geom type="box" size="0.014 0.012 0.03" pos="-0.026 0 0.03" material="blue_plastic"/>
      <site name="rack_b_slot" pos="0 0 0.005" size="0.005" group="4"/>
    </body>
    <body name="tube_b" pos="0.31 0.18 0.05" childclass="labware">
      <freejoint name="tube_b"/>
      <geom name="tube_b_body" type="cylinder" size="0.0085 0.05" pos="0 0 0.005" material="tube" mass="0.015"/>
      <geom name="tube_b_cap" type="cylinder" size="0.009 0.006" pos="0 0 0.055" material="blue_plastic" mass="0.002"/>
    </body>

    <body name="view_target" pos="0.42 0 0.08"/>
  </worldbody>

  <actuator>
    <velocity name="rotor_motor" joint="rotor" kv="0.02" ctrlrange="-20 20" forcerange="-0.02 0.02"/>
  </actuator>

  <contact>
    <exclude body1="centrifuge" body2="centrifuge_lid"/>
    <exclude body1="centrifuge" body2="rotor"/>
    <exclude body1="incubator" body2="incubator_door"/>
  </contact>
</mujoco>
