<?xml version="1.0"?>
<!-- The PUMA-560 joints 2-3 as a planar 2-DOF arm (thesis 3.5.1), for comparing rovo's URDF model
     with the analytic one. Link parameters solved from the lumped coefficients
     h0 = 2.08, h1 = 0.373, h2 = 0.336 kg m^2, g1 = 37.2, g2 = 8.47 N m (g = 9.81 m/s^2), choosing
     m1 = 17.4 kg, m2 = 5.62 kg (the masses of 5.4.1):
       l1 = h1 g / g2, r2 = g2 / (g m2), I2 = h2 - m2 r2^2,
       r1 = (g1/g - m2 l1) / m1, I1 = h0 - m1 r1^2 - m2 l1^2 - h2.
     Both joints turn about -y, so that q = 0 points the arm along +x (horizontal) and positive q lifts it
     against gravity (-z). Motor inertias i_m1 = 4.71, i_m2 = 0.83 kg m^2 are not URDF data: pass them as
     armature. Damping: f1 = 27.6, f2 = 4.54 N m s/rad. Effort limits 156, 63.3 N m. -->
<robot name="puma560-2dof">
  <link name="base"/>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.07839938005842641 0 0" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.5881730715747746" ixy="0" ixz="0" iyy="0.5881730715747746" iyz="0" izz="0.5881730715747746"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.15363072759657695 0 0" rpy="0 0 0"/>
      <mass value="5.62"/>
      <inertia ixx="0.2033545094043826" ixy="0" ixz="0" iyy="0.2033545094043826" iyz="0" izz="0.2033545094043826"/>
    </inertial>
  </link>
  <link name="wrist"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="156" velocity="5"/>
    <dynamics damping="27.6" friction="0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.43201062573789845 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="63.3" velocity="5"/>
    <dynamics damping="4.54" friction="0"/>
  </joint>
  <joint name="wrist_fixed" type="fixed">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0.4331 0 0" rpy="0 0 0"/>
  </joint>
</robot>
