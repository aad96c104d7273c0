"""The experiment vocabulary, ROS-free: scenarios and their realism section.

Below both absmc_bringup (the runners) and absmc_analysis (metrics, reports), which read the
same scenario files through it; nothing here imports rclpy (tested).
"""
