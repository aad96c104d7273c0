<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>absmc_experiment</name>
  <version>0.1.0</version>
  <description>Experiment vocabulary (ROS-free): scenarios, realism, the Trace, its metrics and the metrics document.</description>
  <maintainer email="absmc-maintainers@example.com">ABSMC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>absmc_common</exec_depend>
  <!-- A scenario is validated by the nodes' own parameter lists and core builders. -->
  <exec_depend>absmc_controller</exec_depend>
  <exec_depend>arm_sim</exec_depend>
  <exec_depend>ndo_observer</exec_depend>
  <exec_depend>trajectory_gen</exec_depend>
  <!-- The built-in scenarios' installed folder (absmc_bringup's share, found by name). -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
