"""ROS-free pieces shared by every package: errors, parameter specs, motor model, timing,
spatial helpers."""
