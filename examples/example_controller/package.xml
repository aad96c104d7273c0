<?xml version="1.0"?>
<package format="3">
  <name>example_controller</name>
  <version>0.1.0</version>
  <description>An example controller plugin.</description>
  <maintainer email="you@example.com">you</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>absmc_controller</exec_depend>
  <exec_depend>absmc_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export><build_type>ament_python</build_type></export>
</package>
