"""The ROS-free console scripts of absmc_bringup, light to import: see absmc_common.cli."""

from absmc_common.cli import run_tool


def offline():
    """``ros2 run absmc_bringup offline``: :func:`absmc_bringup.offline.main`."""
    return run_tool('offline', 'absmc_bringup.offline:main')


def prepare():
    """``ros2 run absmc_bringup prepare``: :func:`absmc_bringup.prepare.main`."""
    return run_tool('prepare', 'absmc_bringup.prepare:main')


def sweep():
    """``ros2 run absmc_bringup sweep``: :func:`absmc_bringup.sweep.main`."""
    return run_tool('sweep', 'absmc_bringup.sweep:main')


def tune():
    """``ros2 run absmc_bringup tune``: :func:`absmc_bringup.tune.main`."""
    return run_tool('tune', 'absmc_bringup.tune:main')
