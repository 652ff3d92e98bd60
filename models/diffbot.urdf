<?xml version="1.0"?>
<!--
  diffbot: minimal differential-drive robot for the mrta PyBullet backend.

  Frame: base_link origin = centre of the wheel axle, x forward, z up; the axle is
  wheel_radius = 0.05 m above the ground when the robot stands on a plane.

  Dimensions (SI units):
    chassis box        0.30 (x) x 0.22 (y) x 0.08 (z) m, 2.0 kg, centre at (0.02, 0, 0.03)
                       relative to the axle; ground clearance 0.04 m
    wheels             radius 0.05 m, width 0.03 m, 0.2 kg each, at y = +/-0.13 m
                       ->  axle length (wheel separation) 0.26 m. Drawn as cylinders; the
                       collision shape is a sphere of the wheel radius: a crowned tyre that
                       touches the ground in one point under the hub. (A rigid cylinder
                       touches along its whole width; Bullet gives that line contact 1-4
                       points whose number and places change with the step, and on a
                       rolling wheel it keeps points from earlier steps ahead of and behind
                       the true contact: a random yaw torque and a wheel lock that a
                       torque-limited motor cannot break, so weak or loaded robots stuck
                       for seconds depending on dt.)
    casters            two spheres, radius 0.025 m, 0.1 kg each, fixed at (+/-0.12, 0, -0.025);
                       lateral / rolling / spinning friction 0 (slide freely, as a swivel
                       caster offers no resistance in any direction)
    total mass         2.6 kg, centre of mass about 0.015 m ahead of the axle. Ahead, not
                       behind: a differential drive whose centre of mass trails its axle is
                       unstable in yaw when driving forward (a yaw rate grows with the
                       forward speed, m d v omega), and a torque-limited robot whose wheels
                       both saturate while accelerating has no torque left to stop it.

  Wheel joints (continuous, axis +y):
    velocity limit     30 rad/s  (= 1.5 m/s at the rim: 1.5 x the default nominal 1 m/s)
    effort limit       0.25 N m per wheel (5 N traction each; about 3.8 m/s^2 for the robot)
-->
<robot name="diffbot">
  <material name="blue"><color rgba="0.2 0.35 0.8 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0.02 0 0.03" rpy="0 0 0"/>
      <mass value="2.0"/>
      <!-- solid box 0.30 x 0.22 x 0.08 m -->
      <inertia ixx="0.00913" ixy="0" ixz="0" iyy="0.01607" iyz="0" izz="0.02307"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.30 0.22 0.08"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0.02 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.30 0.22 0.08"/></geometry>
    </collision>
  </link>

  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <!-- solid cylinder r = 0.05 m, h = 0.03 m, spin axis = local y -->
      <inertia ixx="0.00014" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00014"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <contact><lateral_friction value="1.0"/></contact>
  </link>

  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.00014" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00014"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
    <contact><lateral_friction value="1.0"/></contact>
  </link>

  <link name="rear_caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000025" ixy="0" ixz="0" iyy="0.000025" iyz="0" izz="0.000025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="0"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0"/>
    </contact>
  </link>

  <link name="front_caster">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000025" ixy="0" ixz="0" iyy="0.000025" iyz="0" izz="0.000025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
    <contact>
      <lateral_friction value="0"/>
      <rolling_friction value="0"/>
      <spinning_friction value="0"/>
    </contact>
  </link>

  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.13 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0.25" velocity="30.0"/>
  </joint>

  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.13 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0.25" velocity="30.0"/>
  </joint>

  <joint name="rear_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="rear_caster"/>
    <origin xyz="-0.12 0 -0.025" rpy="0 0 0"/>
  </joint>
  <joint name="front_caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_caster"/>
    <origin xyz="0.12 0 -0.025" rpy="0 0 0"/>
  </joint>
</robot>
