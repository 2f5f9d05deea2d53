<!--
  A 7-joint arm with a parallel gripper for MuJoCo / MJX, modelled on the Robai Cyton Epsilon 300
  (paper ref. [54]; public specification: 7 revolute joints plus a gripper, reach about 0.5 m, payload
  about 0.3 kg, light links). Joint axes alternate roll / pitch as on the Cyton:
    shoulder_roll (z), shoulder_pitch (y), shoulder_yaw (z), elbow_pitch (y), wrist_yaw (z),
    wrist_pitch (y), wrist_roll (z); then two fingers on slide joints, coupled by an equality so that
    one actuator opens and closes both.
  Lengths: 0.12 m from the table to the shoulder pitch axis, 0.2 m upper arm (shoulder pitch to elbow),
  0.2 m forearm (elbow to wrist pitch), 0.1 m from the wrist pitch axis to the grip point between the
  finger tips: a reach of 0.5 m from the shoulder. Link masses 0.05-0.2 kg (the real arm weighs about
  2 kg with its servos). Position actuators (rad; m for the gripper) with joint limits; the controller
  integrates velocity commands into their targets (wormjax/tasks/arm/env.py).

  Contacts (issue 19: cheap pairs, so that MJX simulates many scenes fast; the box-box model this
  replaces is robots/cyton_arm/arm_box_contacts.xml):
  * each finger grips through two pad spheres (r 4 mm) on its inner face, 12 mm apart vertically, that
    protrude 2 mm past the face: sphere-box contacts with the cube (4 contact points, a pinch that also
    resists the cube's tilt) and sphere-plane with the table. The fingers' boxes and the palm are visual.
  * the cube is a 3 cm box for the pads and touches the table through eight corner spheres (r 3 mm, inside
    its corners, so it rests on whichever face it lands): sphere-plane contacts, not box-plane.
  * the links pass through each other and the table (contype/conaffinity 0).
  Collision bits (contype / conaffinity): pads 1 / 2|4, table 2 / 0, cube box 4 / 0, cube corners 8 / 2,
  so the pairs are pad-cube (4), pad-table (4) and corner-table (8): 16 candidate contacts, condim 3.
  Solver: Newton, 4 iterations, 4 line-search iterations (the same in MJX and the C engine; 8 until
  2026-12-24: 4 is 1.2x faster in bare MJX at batch 4096, and the shipped controller places as
  before on the development seeds, benchmarks/arm_physics.py --models); a 5 ms timestep, two a
  10 ms control tick. The C engine's per-scene models (wormjax/tasks/arm/env.py,
  scene_models) rerun mj_setConst after scaling the cube's mass: with a stale body_subtreemass,
  implicitfast's free-body terms blew a tumbling released cube up in about one episode in ten
  (benchmarks/arm_contact_stability.py). Contact solref 10 ms (at least two timesteps); the pads'
  solimp 0.99-0.999 (stiffer than the default 0.9-0.95: with the default a held cube creeps 1-1.4 cm down the
  pads in a 2 s carry and one test scene in six slipped out; with it 0.7-1 cm, none).
  Sensors: the joint angles, the finger travel, the grip point, the cube's pose (position and
  quaternion) and whether each pad touches the cube (contact sensors, "found").
  The table top is the plane z = 0; the arm's base stands on it at the origin.
-->
<mujoco model="cyton_arm">
  <compiler angle="radian"/>
  <option timestep="0.005" integrator="implicitfast" cone="pyramidal" iterations="4"
          ls_iterations="4"/>
  <default>
    <joint damping="0.5" armature="0.01"/>
    <geom contype="0" conaffinity="0" material="link"/>
    <position kp="30" forcerange="-8 8"/>
    <default class="corner">
      <geom type="sphere" size="0.003" mass="0" contype="8" conaffinity="2" friction="1.0 0.02 0.001"
            condim="3" solref="0.01 1" rgba="0 0 0 0"/>
    </default>
    <default class="pad">
      <geom type="sphere" size="0.004" contype="1" conaffinity="6" friction="1.5 0.02 0.001"
            solref="0.01 1" solimp="0.99 0.999 0.001" condim="3" mass="0" material="finger"/>
    </default>
  </default>
  <asset>
    <material name="link" rgba="0.85 0.85 0.85 1"/>
    <material name="servo" rgba="0.15 0.15 0.15 1"/>
    <material name="finger" rgba="0.2 0.3 0.8 1"/>
    <material name="object" rgba="0.9 0.5 0.1 1"/>
    <material name="table" rgba="0.55 0.45 0.35 1"/>
    <material name="marker" rgba="0.1 0.8 0.1 0.4"/>
  </asset>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1"/>
    <geom name="table" type="plane" size="1 1 0.05" material="table" contype="2" conaffinity="0"
          friction="1.0 0.02 0.001"/>
    <site name="place_a" pos="0.3 0.1 0.015" size="0.02" material="marker"/>
    <site name="place_b" pos="0.25 -0.2 0.015" size="0.02" material="marker"/>
    <body name="base" pos="0 0 0">
      <geom type="cylinder" size="0.05 0.03" pos="0 0 0.03" mass="0.3" material="servo"/>
      <body name="shoulder" pos="0 0 0.06">
        <joint name="shoulder_roll" axis="0 0 1" range="-2.6 2.6"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.06" size="0.025" mass="0.2"/>
        <body name="upper_arm" pos="0 0 0.06">
          <joint name="shoulder_pitch" axis="0 1 0" range="-1.8 1.8"/>
          <geom type="capsule" fromto="0 0 0 0 0 0.1" size="0.022" mass="0.15"/>
          <body name="upper_arm_2" pos="0 0 0.1">
            <joint name="shoulder_yaw" axis="0 0 1" range="-2.6 2.6"/>
            <geom type="capsule" fromto="0 0 0 0 0 0.1" size="0.02" mass="0.12"/>
            <body name="forearm" pos="0 0 0.1">
              <joint name="elbow_pitch" axis="0 1 0" range="-2.2 2.2"/>
              <geom type="capsule" fromto="0 0 0 0 0 0.1" size="0.018" mass="0.1"/>
              <body name="forearm_2" pos="0 0 0.1">
                <joint name="wrist_yaw" axis="0 0 1" range="-2.6 2.6"/>
                <geom type="capsule" fromto="0 0 0 0 0 0.1" size="0.016" mass="0.08"/>
                <body name="wrist" pos="0 0 0.1">
                  <joint name="wrist_pitch" axis="0 1 0" range="-1.9 1.9"/>
                  <geom type="capsule" fromto="0 0 0 0 0 0.04" size="0.015" mass="0.06"/>
                  <body name="hand" pos="0 0 0.04">
                    <joint name="wrist_roll" axis="0 0 1" range="-2.6 2.6"/>
                    <geom name="palm" type="box" size="0.035 0.012 0.008" pos="0 0 0.008" mass="0.05" material="servo"/>
                    <site name="grip" pos="0 0 0.06" size="0.008"/>
                    <body name="finger_left" pos="0 0 0.016">
                      <joint name="finger_left" type="slide" axis="1 0 0" range="0 0.03"
                             damping="0.2"/>
                      <geom name="finger_left" type="box" size="0.004 0.01 0.025" pos="0.006 0 0.025" mass="0.02"
                            material="finger"/>
                      <geom name="finger_left_pad_low" class="pad" pos="0.004 0 0.036"/>
                      <geom name="finger_left_pad_high" class="pad" pos="0.004 0 0.048"/>
                    </body>
                    <body name="finger_right" pos="0 0 0.016">
                      <joint name="finger_right" type="slide" axis="-1 0 0" range="0 0.03"
                             damping="0.2"/>
                      <geom name="finger_right" type="box" size="0.004 0.01 0.025" pos="-0.006 0 0.025" mass="0.02"
                            material="finger"/>
                      <geom name="finger_right_pad_low" class="pad" pos="-0.004 0 0.036"/>
                      <geom name="finger_right_pad_high" class="pad" pos="-0.004 0 0.048"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="object" pos="0.3 0.1 0.015">
      <freejoint name="object"/>
      <geom name="object" type="box" size="0.015 0.015 0.015" mass="0.05" material="object"
            contype="4" conaffinity="0" friction="1.5 0.02 0.001" condim="3" solref="0.01 1"/>
      <geom name="object_corner_0" class="corner" pos="0.012 0.012 -0.012"/>
      <geom name="object_corner_1" class="corner" pos="0.012 -0.012 -0.012"/>
      <geom name="object_corner_2" class="corner" pos="-0.012 0.012 -0.012"/>
      <geom name="object_corner_3" class="corner" pos="-0.012 -0.012 -0.012"/>
      <geom name="object_corner_4" class="corner" pos="0.012 0.012 0.012"/>
      <geom name="object_corner_5" class="corner" pos="0.012 -0.012 0.012"/>
      <geom name="object_corner_6" class="corner" pos="-0.012 0.012 0.012"/>
      <geom name="object_corner_7" class="corner" pos="-0.012 -0.012 0.012"/>
    </body>
  </worldbody>
  <equality>
    <joint joint1="finger_right" joint2="finger_left" polycoef="0 1 0 0 0"/>
  </equality>
  <contact>
    <exclude body1="finger_left" body2="finger_right"/>
  </contact>
  <actuator>
    <position name="shoulder_roll" joint="shoulder_roll" ctrlrange="-2.6 2.6"/>
    <position name="shoulder_pitch" joint="shoulder_pitch" ctrlrange="-1.8 1.8"/>
    <position name="shoulder_yaw" joint="shoulder_yaw" ctrlrange="-2.6 2.6"/>
    <position name="elbow_pitch" joint="elbow_pitch" ctrlrange="-2.2 2.2"/>
    <position name="wrist_yaw" joint="wrist_yaw" ctrlrange="-2.6 2.6" kp="15"/>
    <position name="wrist_pitch" joint="wrist_pitch" ctrlrange="-1.9 1.9" kp="15"/>
    <position name="wrist_roll" joint="wrist_roll" ctrlrange="-2.6 2.6" kp="10"/>
    <position name="gripper" joint="finger_left" ctrlrange="-0.005 0.03" kp="200" forcerange="-6 6"/>
  </actuator>
  <sensor>
    <jointpos name="q_shoulder_roll" joint="shoulder_roll"/>
    <jointpos name="q_shoulder_pitch" joint="shoulder_pitch"/>
    <jointpos name="q_shoulder_yaw" joint="shoulder_yaw"/>
    <jointpos name="q_elbow_pitch" joint="elbow_pitch"/>
    <jointpos name="q_wrist_yaw" joint="wrist_yaw"/>
    <jointpos name="q_wrist_pitch" joint="wrist_pitch"/>
    <jointpos name="q_wrist_roll" joint="wrist_roll"/>
    <jointpos name="q_gripper" joint="finger_left"/>
    <framepos name="grip_pos" objtype="site" objname="grip"/>
    <framepos name="object_pos" objtype="body" objname="object"/>
    <framequat name="object_quat" objtype="body" objname="object"/>
    <contact name="touch_left_low" geom1="finger_left_pad_low" geom2="object" data="found" num="1"/>
    <contact name="touch_left_high" geom1="finger_left_pad_high" geom2="object" data="found" num="1"/>
    <contact name="touch_right_low" geom1="finger_right_pad_low" geom2="object" data="found" num="1"/>
    <contact name="touch_right_high" geom1="finger_right_pad_high" geom2="object" data="found" num="1"/>
  </sensor>
</mujoco>
