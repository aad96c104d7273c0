<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trajectory_gen</name>
  <version>0.1.0</version>
  <description>Reference trajectory node: position reference with three derivatives.</description>
  <maintainer email="absmc-maintainers@example.com">ABSMC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>absmc_common</exec_depend>
  <exec_depend>absmc_ros</exec_depend>
  <!-- robot_model and urdf/dual_arm.urdf for the Cartesian tasks -->
  <exec_depend>dual_arm_description</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- inverse kinematics; rosdep's convention for a PyPI-only library (requirements.txt) -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
