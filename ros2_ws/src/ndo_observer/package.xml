<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ndo_observer</name>
  <version>0.1.0</version>
  <description>Nonlinear disturbance observer node: publishes the disturbance estimate.</description>
  <maintainer email="absmc-maintainers@example.com">ABSMC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>absmc_common</exec_depend>
  <exec_depend>absmc_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <!-- the observer is tested against the plant it estimates -->
  <test_depend>arm_sim</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
