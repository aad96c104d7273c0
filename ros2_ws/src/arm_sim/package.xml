<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>arm_sim</name>
  <version>0.1.0</version>
  <description>Arm simulator node: motor and multibody dynamics, joint state and /clock.</description>
  <maintainer email="absmc-maintainers@example.com">ABSMC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>absmc_common</exec_depend>
  <exec_depend>absmc_ros</exec_depend>
  <!-- the dual arm's URDF, limits, postures and motor table -->
  <exec_depend>dual_arm_description</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- rosdep's convention for a PyPI-only library (installed from requirements.txt) -->
  <exec_depend>python3-pybullet-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
