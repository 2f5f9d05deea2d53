<!-- The skid-steer Pioneer 3-AT (p3at.xml) on an open floor; used by benchmarks/p3at_conditioning.py
     and tests/test_rover_robot.py. -->
<mujoco model="p3at_skid_scene">
  <include file="p3at.xml"/>
  <worldbody>
    <geom name="floor" type="plane" size="20 20 0.1" contype="1" conaffinity="1"/>
  </worldbody>
</mujoco>
