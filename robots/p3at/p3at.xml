<!--
  Pioneer 3-AT (Adept MobileRobots) for MuJoCo / MJX, from the public datasheet (paper ref. [52]):
  body 0.508 x 0.497 x 0.277 m, 12 kg, four 0.215 m (diameter) wheels, skid steering, 0.7 m/s top speed.
  Wheels are spheres (MJX has no cylinder-box collision) on hinge joints, driven by velocity actuators
  (rad/s); wheel base 0.26 m and track 0.40 m (datasheet drawings). Sensors: a fan of 7 LIDAR rays on
  the right side (the parking side) and 2 rear sonars, as MuJoCo rangefinders (m, -1 when nothing is hit
  within the ray's cutoff).
  This file is the robot alone; robots/parking_street/street.xml includes it into a scene.
-->
<mujoco model="p3at">
  <compiler angle="radian"/>
  <option timestep="0.005" integrator="implicitfast"/>
  <default>
    <joint damping="0.02"/>
    <geom friction="0.8 0.02 0.001" solref="0.01 1"/>
    <velocity kv="10" ctrlrange="-7 7" forcerange="-20 20"/>
    <site size="0.01" rgba="1 0 0 1"/>
  </default>
  <asset>
    <material name="body" rgba="0.75 0.1 0.1 1"/>
    <material name="wheel" rgba="0.1 0.1 0.1 1"/>
  </asset>
  <worldbody>
    <body name="chassis" pos="0 0 0.1475">
      <freejoint name="root"/>
      <!-- 12 kg in all: 10 kg chassis + 4 x 0.5 kg wheels -->
      <geom name="chassis" type="box" size="0.254 0.2 0.09" pos="0 0 0.06" mass="10" material="body"
            contype="2" conaffinity="4"/>
      <site name="lidar_origin" pos="0 -0.2 0.16"/>
      <site name="lidar_0" pos="0 -0.2 0.16" zaxis="0.0 -1 0"/>
      <site name="lidar_1" pos="0 -0.2 0.16" zaxis="0.268 -1 0"/>
      <site name="lidar_2" pos="0 -0.2 0.16" zaxis="-0.268 -1 0"/>
      <site name="lidar_3" pos="0 -0.2 0.16" zaxis="0.577 -1 0"/>
      <site name="lidar_4" pos="0 -0.2 0.16" zaxis="-0.577 -1 0"/>
      <site name="lidar_5" pos="0 -0.2 0.16" zaxis="1.0 -1 0"/>
      <site name="lidar_6" pos="0 -0.2 0.16" zaxis="-1.0 -1 0"/>
      <site name="sonar_rear_left" pos="-0.255 0.1 0.1" zaxis="-1 0 0"/>
      <site name="sonar_rear_right" pos="-0.255 -0.1 0.1" zaxis="-1 0 0"/>
      <body name="wheel_front_left" pos="0.13 0.2 -0.04">
        <joint name="wheel_front_left" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.1075" mass="0.5" material="wheel" contype="1" conaffinity="1"/>
      </body>
      <body name="wheel_rear_left" pos="-0.13 0.2 -0.04">
        <joint name="wheel_rear_left" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.1075" mass="0.5" material="wheel" contype="1" conaffinity="1"/>
      </body>
      <body name="wheel_front_right" pos="0.13 -0.2 -0.04">
        <joint name="wheel_front_right" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.1075" mass="0.5" material="wheel" contype="1" conaffinity="1"/>
      </body>
      <body name="wheel_rear_right" pos="-0.13 -0.2 -0.04">
        <joint name="wheel_rear_right" type="hinge" axis="0 1 0"/>
        <geom type="sphere" size="0.1075" mass="0.5" material="wheel" contype="1" conaffinity="1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="wheel_front_left" joint="wheel_front_left"/>
    <velocity name="wheel_rear_left" joint="wheel_rear_left"/>
    <velocity name="wheel_front_right" joint="wheel_front_right"/>
    <velocity name="wheel_rear_right" joint="wheel_rear_right"/>
  </actuator>
  <sensor>
    <rangefinder name="lidar_0" site="lidar_0" cutoff="3"/>
    <rangefinder name="lidar_1" site="lidar_1" cutoff="3"/>
    <rangefinder name="lidar_2" site="lidar_2" cutoff="3"/>
    <rangefinder name="lidar_3" site="lidar_3" cutoff="3"/>
    <rangefinder name="lidar_4" site="lidar_4" cutoff="3"/>
    <rangefinder name="lidar_5" site="lidar_5" cutoff="3"/>
    <rangefinder name="lidar_6" site="lidar_6" cutoff="3"/>
    <rangefinder name="sonar_rear_left" site="sonar_rear_left" cutoff="3"/>
    <rangefinder name="sonar_rear_right" site="sonar_rear_right" cutoff="3"/>
  </sensor>
</mujoco>
