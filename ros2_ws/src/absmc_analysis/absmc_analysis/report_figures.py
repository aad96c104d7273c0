"""The report's figures of one run, rendered in this process or in forked workers (ROS-free).

:func:`make_figures` lists every figure of a run (absmc_analysis.plots and, for a realistic
plant, absmc_analysis.plots_realism) and draws them into a directory.
"""

import multiprocessing
from pathlib import Path
import signal
import sys
import threading

import numpy as np

from absmc_analysis import plots, plots_realism


def has_cartesian(trace):
    """Whether the trace holds end-effector positions and references, shape (K, arms, 3)."""
    position = getattr(trace, 'ee_position', None)
    reference = getattr(trace, 'ee_reference', None)
    return (position is not None and reference is not None and np.ndim(position) == 3
            and np.shape(position) == np.shape(reference) and np.shape(position)[2] == 3
            and np.shape(position)[0] == np.shape(trace.time)[0])


def make_figures(trace, out_dir, window_start=None, observer_used=True, jobs=1,
                 realistic=None):
    """Write every figure of a run into out_dir.

    Parameters
    ----------
    trace : Trace
    out_dir : Path
    window_start : float, optional
        Evaluation start in s (marked; error axes scaled to the window).
    observer_used : bool
        False notes on the disturbance figures that the controller ignored the estimate.
    jobs : int
        Worker processes rendering figures (forked, when :func:`fork_is_safe`; else, or
        with 1, the figures are rendered in this process).
    realistic : bool, optional
        Add the realistic plant's figures (absmc_analysis.plots_realism: measured against
        true, effort spectrum, stick-slip); default: when the trace holds measurements.

    Returns
    -------
    list of (str, str)
        (section title, file name) per figure, in report order.
    """
    out = Path(out_dir)
    name = f'{trace.scenario or "run"}, {plots.controller_label(trace.controller)}'
    figures = [
        ('Position tracking', 'tracking.png',
         lambda p: plots.plot_tracking(trace, p, window_start,
                                       f'Position tracking ({name})')),
        ('Tracking error', 'tracking_error.png',
         lambda p: plots.plot_error(trace, p, window_start,
                                    f'Tracking error e = x1 - yd ({name})')),
        ('Controller output', 'command.png',
         lambda p: plots.plot_command(trace, p, window_start,
                                      f'Controller output u ({name})')),
    ]
    note = '' if observer_used else ' (estimate not used by this controller)'
    for channel, (label, unit) in enumerate(plots.CHANNELS):
        what = ('NDO estimate and true disturbance' if trace.estimated_disturbance is not None
                else 'True disturbance (no observer estimate)')
        figures.append((f'Disturbance {label}', f'disturbance_{label.lower()}.png',
                        lambda p, c=channel, w=what, lab=label, u=unit: plots.plot_disturbance(
                            trace, p, c, window_start, f'{w}, {lab} ({u}){note}')))
    if trace.diagnostics is not None:
        for index in range(trace.diagnostics.shape[1]):
            label = (trace.diagnostic_labels[index] if index < len(trace.diagnostic_labels)
                     else f'signal_{index}')
            title = plots.DIAGNOSTIC_TITLES.get(label, (label, ''))[0]
            figures.append((f'Controller signal: {title}', f'diagnostic_{label}.png',
                            lambda p, i=index, t=title: plots.plot_diagnostic(
                                trace, p, i, window_start, f'{t} ({name})')))
    if has_cartesian(trace):
        arms = plots.arm_labels(trace.ee_position.shape[1])
        figures.append(('End-effector path', 'ee_path.png',
                        lambda p: plots.plot_ee_path(trace.time, trace.ee_position,
                                                     trace.ee_reference, p, window_start,
                                                     arms)))
        figures.append(('End-effector error', 'ee_error.png',
                        lambda p: plots.plot_ee_error(trace.time, trace.ee_position,
                                                      trace.ee_reference, p, window_start,
                                                      arms)))
    if (plots_realism.is_realistic(trace) if realistic is None else realistic):
        figures += plots_realism.realism_figures(trace, window_start, name)
    jobs = max(1, min(int(jobs or 1), len(figures)))
    if jobs > 1 and fork_is_safe():
        # Rendering is matplotlib-bound; forked workers inherit the trace (copy-on-write,
        # nothing pickled but the figure's index).
        global _PENDING
        _PENDING = [(draw, out / filename) for _, filename, draw in figures]
        try:
            with multiprocessing.get_context('fork').Pool(jobs, _ignore_sigint) as pool:
                pool.map(_draw_pending, range(len(figures)), chunksize=1)
        finally:
            _PENDING = None
    else:
        for _, filename, draw in figures:
            draw(out / filename)
    return [(title, filename) for title, filename, _ in figures]


_PENDING = None


def fork_is_safe():
    """Whether figure workers may be forked from this process.

    Not when other Python threads run or the ROS middleware is loaded (rclpy: DDS threads
    hold locks that a forked child inherits locked; a test that had spun nodes deadlocked
    in a worker). The report's own process loads neither.
    """
    return ('fork' in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1 and 'rclpy' not in sys.modules)


def _ignore_sigint():
    # Ctrl-C reaches the whole process group: the parent stops the pool, so a worker's own
    # KeyboardInterrupt would only add a traceback.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _draw_pending(index):
    draw, path = _PENDING[index]
    draw(path)
