<!--
  Pioneer 3-AT (Adept MobileRobots), a faithful skid-steer model for MuJoCo / MJX (issue 18, item 1).
  Datasheet figures: body 0.508 x 0.497 x 0.277 m (L x W x H, wheels included), 12 kg, four 0.215 m
  wheels, 0.7 m/s top speed, 140 deg/s top rotation, skid steering (the left pair and the right pair
  are each driven together). Track 0.40 m between wheel centres (the figure the issue quotes from the
  datasheet drawings), wheel base 0.268 m (from memory of public simulator descriptions; neither
  was checked against a drawing here: the search tool found none).
  Turning comes only from the wheels' friction on the ground: there is no kinematic correction.
  Wheels: one sphere per wheel (r = 0.1075 m) on a hinge joint. MJX has no cylinder collisions;
  a sphere gives one contact point per wheel, the cheapest contact (4 contacts in all), and its
  rolling is exact about any axis, so it rolls smoothly while slipping sideways (a capsule along the
  axle, 2 contacts per wheel, was also tried: see docs/rover.md).
  Chassis: a collision box of the full datasheet footprint 0.508 x 0.497, from 0.08 m above the
  ground to 0.277 m; it does not collide with the floor or its own wheels (contype/conaffinity), only
  with obstacles that have conaffinity 2 or contype 4.
  Actuators: wheel velocity servos (rad/s), kv 30 N m s/rad, ctrlrange +-6.5 rad/s
  (0.7 m/s / 0.1075 m), torque limit +-10 N m per wheel. Each wheel joint has armature 0.3 kg m^2
  (the geared motor's reflected inertia, exaggerated): MuJoCo softens a friction direction in
  proportion to its inverse inertia, so with bare 0.5 kg sphere wheels the wheels' own (rolling)
  direction is far softer than the sideways one and the rover hardly turns (yaw rate 0.13-0.16 of
  the command); with the armature it reaches 0.57-0.72 of it, chi = 1.25-1.64.
  Contact and solver settings (chosen by benchmarks/p3at_conditioning.py, see docs/rover.md):
  elliptic cone, condim 3, friction 1.0, solref 0.02 1 (the stiffest MuJoCo allows at this
  timestep), solimp 0.9 0.95 0.001; Euler (explicit actuators; MJX's implicitfast differs from the
  C engine's), timestep 0.01 s = one physics step per 10 ms control step; Newton solver, 8
  iterations, 8 line-search iterations, tolerance 1e-10 (in effect a fixed iteration count).
  This file is the robot alone; robots/p3at_skid/scene.xml adds a floor.
-->
<mujoco model="p3at_skid">
  <compiler angle="radian"/>
  <option timestep="0.01" integrator="Euler" cone="elliptic" solver="Newton"
          iterations="8" ls_iterations="8" tolerance="1e-10"/>
  <default>
    <joint damping="0.01" armature="0.3"/>
    <geom friction="1.0 0.005 0.0001" condim="3" solref="0.02 1" solimp="0.9 0.95 0.001"/>
    <velocity kv="30" ctrlrange="-6.5 6.5" forcerange="-10 10"/>
    <site size="0.01" rgba="1 0 0 1"/>
  </default>
  <asset>
    <material name="body" rgba="0.75 0.1 0.1 1"/>
    <material name="wheel" rgba="0.1 0.1 0.1 1"/>
  </asset>
  <worldbody>
    <body name="chassis" pos="0 0 0.1075">
      <freejoint name="root"/>
      <!-- 12 kg in all: 10 kg chassis + 4 x 0.5 kg wheels. Box from z = 0.08 m to 0.277 m. -->
      <geom name="chassis" type="box" size="0.254 0.2485 0.0985" pos="0 0 0.071" mass="10"
            material="body" contype="2" conaffinity="4"/>
      <site name="lidar_origin" pos="0 -0.2485 0.12"/>
      <body name="wheel_front_left" pos="0.134 0.2 0">
        <joint name="wheel_front_left" type="hinge" axis="0 1 0"/>
        <geom name="wheel_front_left" type="sphere" size="0.1075" mass="0.5" material="wheel"
              contype="1" conaffinity="1"/>
      </body>
      <body name="wheel_rear_left" pos="-0.134 0.2 0">
        <joint name="wheel_rear_left" type="hinge" axis="0 1 0"/>
        <geom name="wheel_rear_left" type="sphere" size="0.1075" mass="0.5" material="wheel"
              contype="1" conaffinity="1"/>
      </body>
      <body name="wheel_front_right" pos="0.134 -0.2 0">
        <joint name="wheel_front_right" type="hinge" axis="0 1 0"/>
        <geom name="wheel_front_right" type="sphere" size="0.1075" mass="0.5" material="wheel"
              contype="1" conaffinity="1"/>
      </body>
      <body name="wheel_rear_right" pos="-0.134 -0.2 0">
        <joint name="wheel_rear_right" type="hinge" axis="0 1 0"/>
        <geom name="wheel_rear_right" type="sphere" size="0.1075" mass="0.5" material="wheel"
              contype="1" conaffinity="1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <velocity name="wheel_front_left" joint="wheel_front_left"/>
    <velocity name="wheel_rear_left" joint="wheel_rear_left"/>
    <velocity name="wheel_front_right" joint="wheel_front_right"/>
    <velocity name="wheel_rear_right" joint="wheel_rear_right"/>
  </actuator>
</mujoco>
