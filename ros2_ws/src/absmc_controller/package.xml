<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>absmc_controller</name>
  <version>0.1.0</version>
  <description>Adaptive backstepping sliding-mode controller node (and baselines).</description>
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
  <!-- closed-loop tests against the plant and the reference -->
  <test_depend>arm_sim</test_depend>
  <test_depend>trajectory_gen</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
