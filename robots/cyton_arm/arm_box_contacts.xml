<!--
  The arm as issue 6 built it, with box fingers, a box palm and a box cube (box-box and box-plane
  contacts): kept for the grip-mode environment (wormjax/tasks/arm/grip_env.py) until its controller is
  replaced, and as the baseline of benchmarks/arm_physics.py. arm.xml is the model the tasks use.

  A 7-joint arm with a parallel gripper for MuJoCo / MJX, modelled on the Robai Cyton Epsilon 300
  (paper ref. [54]; public specification: 7 revolute joints plus a gripper, reach about 0.5 m, payload
  about 0.3 kg, light links). Joint axes alternate roll / pitch as on the Cyton:
    shoulder_roll (z), shoulder_pitch (y), shoulder_yaw (z), elbow_pitch (y), wrist_yaw (z),
    wrist_pitch (y), wrist_roll (z); then two fingers on slide joints, coupled by an equality so that
    one actuator opens and closes both.
  Lengths: 0.12 m from the table to the shoulder pitch axis, 0.2 m upper arm (shoulder pitch to elbow),
  0.2 m forearm (elbow to wrist pitch), 0.1 m from the wrist pitch axis to the grip point between the
  finger tips: a reach of 0.5 m from the shoulder. Link masses 0.05-0.2 kg (the real arm weighs about 2 kg with its servos).
  Position actuators (rad; m for the gripper) with joint limits; the controller integrates velocity
  commands into their targets (wormjax/envs/arm.py).
  Collisions: only the fingers, the palm and the object collide, with the object and with the table
  (box-box and box-plane, both in MJX); the links pass through each other (contype/conaffinity 0),
  which keeps MJX's contact count at 6 pairs.
  The table top is the plane z = 0; the arm's base stands on it at the origin.
-->
<mujoco model="cyton_arm">
  <compiler angle="radian"/>
  <option timestep="0.005" integrator="implicitfast" cone="pyramidal"/>
  <default>
    <joint damping="0.5" armature="0.01"/>
    <geom contype="0" conaffinity="0" material="link"/>
    <position kp="30" forcerange="-8 8"/>
    <default class="finger">
      <geom type="box" contype="1" conaffinity="1" friction="1.5 0.02 0.001" solref="0.005 1"
            condim="4" material="finger"/>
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
    <geom name="table" type="plane" size="1 1 0.05" material="table" contype="2" conaffinity="1"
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
                    <geom name="palm" class="finger" size="0.035 0.012 0.008" pos="0 0 0.008"
                          mass="0.05" material="servo"/>
                    <site name="grip" pos="0 0 0.06" size="0.008"/>
                    <body name="finger_left" pos="0 0 0.016">
                      <joint name="finger_left" type="slide" axis="1 0 0" range="0 0.03"
                             damping="0.2"/>
                      <geom name="finger_left" class="finger" size="0.004 0.01 0.025"
                            pos="0.006 0 0.025" mass="0.02"/>
                    </body>
                    <body name="finger_right" pos="0 0 0.016">
                      <joint name="finger_right" type="slide" axis="-1 0 0" range="0 0.03"
                             damping="0.2"/>
                      <geom name="finger_right" class="finger" size="0.004 0.01 0.025"
                            pos="-0.006 0 0.025" mass="0.02"/>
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
            contype="1" conaffinity="3" friction="1.5 0.02 0.001" condim="4" solref="0.005 1"/>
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
  </sensor>
</mujoco>
