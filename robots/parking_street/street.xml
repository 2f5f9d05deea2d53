<!--
  A parking street for the Pioneer 3-AT: a floor, a row of four parked cars (boxes 0.9 x 0.5 x 0.4 m,
  scaled to the rover) on the rover's right with one free spot between the second and third car, and an
  obstacle at the back of the spot (for the collision-avoidance test). The rover starts at the origin
  heading +x. Car and obstacle positions are randomised per rollout by moving their bodies
  (wormjax's parking environment does this on the MJX model).
  Collision groups: wheels (contype 1) touch the floor only; the chassis (contype 2, conaffinity 4) touches
  cars and the obstacle (contype 4, conaffinity 2); cars do not touch the floor.
-->
<mujoco model="parking_street">
  <include file="../p3at/p3at.xml"/>
  <asset>
    <material name="floor" rgba="0.45 0.45 0.45 1"/>
    <material name="car" rgba="0.2 0.35 0.8 1"/>
    <material name="obstacle" rgba="0.9 0.6 0.1 1"/>
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="20 20 0.1" material="floor" contype="1" conaffinity="1"/>
    <body name="car_0" pos="-0.6 -1.0 0.2"><geom type="box" size="0.45 0.25 0.2" material="car" contype="4" conaffinity="2"/></body>
    <body name="car_1" pos="0.5 -1.0 0.2"><geom type="box" size="0.45 0.25 0.2" material="car" contype="4" conaffinity="2"/></body>
    <body name="car_2" pos="2.2 -1.0 0.2"><geom type="box" size="0.45 0.25 0.2" material="car" contype="4" conaffinity="2"/></body>
    <body name="car_3" pos="3.3 -1.0 0.2"><geom type="box" size="0.45 0.25 0.2" material="car" contype="4" conaffinity="2"/></body>
    <body name="obstacle" pos="1.35 -1.55 0.2"><geom type="box" size="0.6 0.05 0.2" material="obstacle" contype="4" conaffinity="2"/></body>
  </worldbody>
</mujoco>
