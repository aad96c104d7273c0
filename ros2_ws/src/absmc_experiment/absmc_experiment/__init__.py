"""The experiment vocabulary, ROS-free: scenarios, realism, the Trace and its metrics.

Below both absmc_bringup (the runners) and absmc_analysis (bags, reports), which read the
same scenario files through it and evaluate a run with the same code: scenario.py and
realism.py (the scenario and its realism section), metrics.py (the Trace, compute_metrics),
realism_signals.py (a realistic run's signals and metric), document.py (the one builder of
metrics.json). Nothing here imports rclpy (tested).
"""
