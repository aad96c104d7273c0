"""The dual-arm robot's description (ROS-free): URDF generator, limits, postures, motors."""
