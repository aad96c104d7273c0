"""The console scripts of absmc_analysis (setup.py), light to import: see absmc_common.cli."""

from absmc_common.cli import run_tool


def bag_metrics():
    """``ros2 run absmc_analysis bag_metrics``: :func:`absmc_analysis.bag_metrics.main`."""
    return run_tool('bag_metrics', 'absmc_analysis.bag_metrics:main')


def report():
    """``ros2 run absmc_analysis report``: :func:`absmc_analysis.report.main`."""
    return run_tool('report', 'absmc_analysis.report:main')


def compare():
    """``ros2 run absmc_analysis compare``: :func:`absmc_analysis.compare.main`."""
    return run_tool('compare', 'absmc_analysis.compare:main')


def reevaluate():
    """``ros2 run absmc_analysis reevaluate``: :func:`absmc_analysis.reevaluate.main`."""
    return run_tool('reevaluate', 'absmc_analysis.reevaluate:main')
