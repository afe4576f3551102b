<mujoco model="imitgym_scene">
  <!-- The world of Billard et al. (2004): the DB humanoid mounted at the pelvis, facing a table
       with three coloured boxes it can push. Dimensions and their sources: mjcf/README.md. -->
  <compiler angle="radian" autolimits="true"/>
  <!-- 2 ms physics step: DB's 500 Hz servo rate. implicitfast integrates the joint damping
       implicitly, which keeps the light wrist and eye links stable at this step. -->
  <!-- Sleeping islands: a box at rest (every velocity under sleep_tolerance, 1 mm/s, MuJoCo's
       default, for 10 steps) leaves the pipeline until something awake touches it, so the two
       boxes a push leaves alone cost no contact solving; the robot, actuated, never sleeps.
       A third less physics a push (BENCHMARKS.md); `tests/sleep.rs` in imitgym-sim shows the
       boxes fall asleep, wake when a box lands on them and that a checkpoint keeps it bit for
       bit. -->
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.81" cone="elliptic"
          sleep_tolerance="0.001">
    <flag sleep="enable"/>
  </option>
  <size memory="8M"/>
  <statistic center="0.3 0 1.0" extent="1.4"/>

  <visual>
    <global offwidth="1920" offheight="1080" azimuth="150" elevation="-20"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <map znear="0.01"/>
  </visual>

  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.42 0.44 0.46" rgb2="0.36 0.38 0.40"
             width="512" height="512"/>
    <material name="floor" texture="floor" texrepeat="6 6" reflectance="0.05"/>
    <material name="wood" rgba="0.55 0.40 0.25 1"/>
    <material name="green" rgba="0.10 0.75 0.20 1"/>
    <material name="pink" rgba="0.98 0.40 0.70 1"/>
    <material name="blue" rgba="0.12 0.30 0.95 1"/>
  </asset>

  <include file="no_such_robot.xml"/>

  <worldbody>
    <light name="key" pos="1.2 -1.0 2.8" dir="-0.4 0.35 -1" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <light name="fill" pos="-0.5 1.5 2.5" dir="0.3 -0.5 -1" diffuse="0.25 0.25 0.25" castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="floor" contype="1" conaffinity="3"/>

    <!-- The table: top surface at z = 0.95 m, front edge 0.15 m in front of the pelvis. -->
    <body name="table" pos="0.45 0 0">
      <geom name="table_top" type="box" pos="0 0 0.93" size="0.30 0.45 0.02" material="wood"
            contype="1" conaffinity="3" friction="0.4 0.005 0.0001"/>
      <geom type="box" pos="0.26 0.41 0.455" size="0.025 0.025 0.455" material="wood" contype="0" conaffinity="0"/>
      <geom type="box" pos="0.26 -0.41 0.455" size="0.025 0.025 0.455" material="wood" contype="0" conaffinity="0"/>
      <geom type="box" pos="-0.26 0.41 0.455" size="0.025 0.025 0.455" material="wood" contype="0" conaffinity="0"/>
      <geom type="box" pos="-0.26 -0.41 0.455" size="0.025 0.025 0.455" material="wood" contype="0" conaffinity="0"/>
      <site name="table_top" pos="0 0 0.95" size="0.01" group="4"/>
    </body>

    <!-- Three 7 cm boxes of 300 g, in reach of both hands (mjcf/README.md). -->
    <body name="box_green" pos="0.36 0.17 0.985">
      <freejoint name="box_green"/>
      <geom name="box_green" type="box" size="0.035 0.035 0.035" mass="0.3" material="green"
            contype="1" conaffinity="3" friction="0.4 0.005 0.0001"/>
    </body>
    <body name="box_pink" pos="0.48 0 0.985">
      <freejoint name="box_pink"/>
      <geom name="box_pink" type="box" size="0.035 0.035 0.035" mass="0.3" material="pink"
            contype="1" conaffinity="3" friction="0.4 0.005 0.0001"/>
    </body>
    <body name="box_blue" pos="0.36 -0.17 0.985">
      <freejoint name="box_blue"/>
      <geom name="box_blue" type="box" size="0.035 0.035 0.035" mass="0.3" material="blue"
            contype="1" conaffinity="3" friction="0.4 0.005 0.0001"/>
    </body>

    <!-- Cameras: the whole scene from the front-left, and the table from above. -->
    <camera name="overview" pos="1.9 1.3 1.75" xyaxes="-0.564 0.826 0 -0.33 -0.225 0.917" fovy="45"/>
    <camera name="top" pos="0.45 0 2.1" xyaxes="0 1 0 -1 0 0" fovy="45"/>
  </worldbody>
</mujoco>
