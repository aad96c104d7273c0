"""The ROS side shared by the nodes: node lifecycle, parameter descriptors, QoS, sim time.

Every module here imports rclpy; the ROS-free pieces stay in absmc_common.
"""
