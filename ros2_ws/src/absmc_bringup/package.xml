<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>absmc_bringup</name>
  <version>0.1.0</version>
  <description>Scenarios, offline runner and recorder that bring the ABSMC graph up.</description>
  <maintainer email="absmc-maintainers@example.com">ABSMC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>absmc_common</exec_depend>
  <exec_depend>absmc_ros</exec_depend>
  <exec_depend>absmc_experiment</exec_depend>
  <exec_depend>dual_arm_description</exec_depend>
  <exec_depend>arm_sim</exec_depend>
  <exec_depend>ndo_observer</exec_depend>
  <exec_depend>trajectory_gen</exec_depend>
  <exec_depend>absmc_controller</exec_depend>
  <exec_depend>absmc_analysis</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- *-pip keys: rosdep's convention for PyPI-only libraries; set-up installs them from
       requirements.txt (tests/test_package_deps.py checks every import is declared). -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>
  <exec_depend>python3-dask-pip</exec_depend>
  <exec_depend>python3-optuna-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-mcap-ros2-support-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
