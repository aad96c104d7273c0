"""Figures of a run and of several runs (ROS-free; matplotlib's Agg backend, no pyplot).

Every figure is a :class:`matplotlib.figure.Figure` rendered straight to PNG, so nothing
here needs a display or touches pyplot's global state. Long runs are decimated *for
display only* (:func:`envelope`): each line keeps, per bucket of samples, the smallest and
the largest value in time order, so chattering and peaks stay visible with a few thousand
points per line. Metrics are never computed from decimated data.

Joint panels are laid out by :func:`grid_shape`: one column for up to three joints, two
columns (left arm, right arm) for the dual-arm robot's 14 joints, about square otherwise.
"""

import math

import matplotlib
from matplotlib.figure import Figure
import numpy as np

matplotlib.use('Agg')

# Points per plotted line; an envelope keeps two per bucket.
DISPLAY_POINTS = 2000
DPI = 100

CONTROLLER_LABELS = {
    'absmc': 'ABSMC + NDO',
    'absmc_no_ndo': 'ABSMC, no NDO',
    'smc_sign': 'back-stepping SMC (sgn)',
    'pid_rc': 'PID + RC',
}

DIAGNOSTIC_TITLES = {
    's1': ('sliding surface s1', 'rad'),
    's2': ('sliding surface s2', 'rad/s'),
    's3': ('sliding surface s3', 'A'),
    'delta3': ('adaptive gain Delta3', 'A/s'),
    'error': ('PID error e = yd - x1', 'rad'),
    'repetitive_signal': ('repetitive-control signal', 'V'),
    'integral': ('PID integral of e', 'rad*s'),
}

CHANNELS = (('D2', 'rad/s²'), ('D3', 'A/s'))
AXES = ('x', 'y', 'z')


def controller_label(name):
    """Readable name of a controller type (the name itself when unknown)."""
    return CONTROLLER_LABELS.get(name, name or 'unknown controller')


# --- decimation --------------------------------------------------------------------------
def envelope(t, y, max_points=DISPLAY_POINTS):
    """Min/max decimation of samples for display.

    Parameters
    ----------
    t : ndarray, shape (K,)
        Sample times in s, increasing.
    y : ndarray, shape (K,) or (K, c)
        Values; each column is decimated on its own.
    max_points : int
        Largest number of points returned per column.

    Returns
    -------
    t_out : ndarray, shape (P,) or (P, c)
        Times of the points kept (per column when y has columns and was decimated).
    y_out : ndarray, shape (P,) or (P, c)
        Per bucket of samples, its minimum and its maximum, in time order; the input
        itself when K <= max_points.
    """
    t = np.asarray(t)
    y = np.asarray(y)
    count = t.shape[0]
    if count <= max_points or max_points < 4:
        return t, y
    flat = y.reshape(count, -1)
    buckets = max_points // 2
    size = -(-count // buckets)
    buckets = -(-count // size)
    padded = buckets * size
    if padded != count:
        # Repeat the last sample: it changes neither a bucket's minimum nor its maximum.
        flat = np.concatenate((flat, np.repeat(flat[-1:], padded - count, axis=0)))
    blocks = flat.reshape(buckets, size, flat.shape[1])
    # NaNs (a signal not recorded over a stretch) would make argmin arbitrary: ignore them.
    finite = np.isfinite(blocks)
    low = np.where(finite, blocks, np.inf).argmin(axis=1)
    high = np.where(finite, blocks, -np.inf).argmax(axis=1)
    first = np.minimum(low, high)
    second = np.maximum(low, high)
    base = (np.arange(buckets) * size)[:, None]
    index = np.stack((base + first, base + second), axis=1).reshape(2 * buckets, -1)
    index = np.minimum(index, count - 1)
    values = np.take_along_axis(flat, index, axis=0)
    times = t[index]
    if y.ndim == 1:
        return times[:, 0], values[:, 0]
    return times, values.reshape((values.shape[0],) + y.shape[1:])


def decimate_uniform(y, max_points=DISPLAY_POINTS):
    """Every m-th sample (m chosen so at most max_points remain), for paths in a plane.

    Parameters
    ----------
    y : ndarray, shape (K, ...)

    Returns
    -------
    ndarray, shape (P, ...)
        Includes the last sample.
    """
    count = y.shape[0]
    if count <= max_points:
        return y
    step = -(-count // max_points)
    index = np.arange(0, count, step)
    if index[-1] != count - 1:
        index = np.append(index, count - 1)
    return y[index]


# --- layout --------------------------------------------------------------------------------
def grid_shape(n):
    """(rows, columns) of n joint panels."""
    if n <= 3:
        return n, 1
    if n == 14:
        return 7, 2
    columns = int(math.ceil(math.sqrt(n)))
    return int(math.ceil(n / columns)), columns


def _figure(rows, columns, panel_height=2.2, panel_width=None, sharex=True):
    """A figure of rows x columns panels with fixed margins in inches.

    Fixed margins instead of matplotlib's constrained layout, which costs more than the
    drawing itself for a 14-panel figure.
    """
    width = (panel_width or (9.0 if columns == 1 else 5.0)) * columns
    height = max(panel_height * rows + 1.0, 3.2)
    figure = Figure(figsize=(width, height), dpi=DPI)
    left, right, top, bottom = 1.0, 0.25, 0.65, 0.55
    figure.subplots_adjust(left=left / width, right=1.0 - right / width,
                           top=1.0 - top / height, bottom=bottom / height,
                           hspace=0.35 if sharex else 0.45, wspace=0.28)
    axes = figure.subplots(rows, columns, squeeze=False, sharex=sharex)
    return figure, axes


def _joint_order(names):
    """Panel index of every joint: a left_/right_ pair of arms fills the two columns."""
    n = len(names)
    rows, columns = grid_shape(n)
    left = [k for k, name in enumerate(names) if name.startswith('left_')]
    right = [k for k, name in enumerate(names) if name.startswith('right_')]
    if columns == 2 and len(left) == len(right) == rows:
        order = {}
        for row, (a, b) in enumerate(zip(left, right)):
            order[a] = (row, 0)
            order[b] = (row, 1)
        return order
    return {k: divmod(k, columns) for k in range(n)}


def _joint_panels(names, panel_height=2.2):
    rows, columns = grid_shape(len(names))
    figure, axes = _figure(rows, columns, panel_height)
    order = _joint_order(names)
    used = set(order.values())
    for r in range(rows):
        for c in range(columns):
            if (r, c) not in used:
                axes[r, c].set_visible(False)
    # Time ticks and label under the lowest visible panel of every column.
    for c in range(columns):
        visible = [r for r in range(rows) if (r, c) in used]
        if visible:
            axes[visible[-1], c].xaxis.set_tick_params(labelbottom=True)
            axes[visible[-1], c].set_xlabel('t (s)')
    return figure, [axes[order[k]] for k in range(len(names))]


def _mark_window(ax, window_start):
    if window_start is not None and window_start > 0.0:
        ax.axvline(window_start, color='0.6', linestyle=':', linewidth=0.8)


def _scale_to_window(ax, t, values, window_start, margin=1.3):
    """Y limits from the evaluation window (the start-up transient may leave the axes)."""
    if window_start is None:
        return
    _limit_to(ax, np.asarray(values)[t >= window_start], values, margin)


def _limit_to(ax, window, values, margin=1.3):
    """Y limits that hold window, set only when values reach beyond them."""
    window = window[np.isfinite(window)]
    if window.size == 0:
        return
    low, high = float(window.min()), float(window.max())
    span = high - low
    pad = 0.5 * (margin - 1.0) * span if span > 0.0 else max(abs(high), 1e-12) * 0.5
    if np.nanmin(values) < low - pad or np.nanmax(values) > high + pad:
        ax.set_ylim(low - pad, high + pad)


def save(figure, path):
    """Render a figure to PNG; return the path."""
    figure.savefig(path, dpi=DPI)
    figure.clear()
    return path


# --- one run -------------------------------------------------------------------------------
def plot_tracking(trace, path, window_start=None, title=''):
    """Joint position against the reference, per joint (rad)."""
    figure, panels = _joint_panels(trace.joint_names)
    t = trace.time
    tq, q = envelope(t, trace.position)
    tr, r = envelope(t, trace.reference[:, 0, :])
    for j, ax in enumerate(panels):
        ax.plot(tr[:, j] if tr.ndim == 2 else tr, r[:, j], color='k', linestyle='--',
                linewidth=1.0, label='reference yd')
        ax.plot(tq[:, j] if tq.ndim == 2 else tq, q[:, j], color='C0', linewidth=1.0,
                label='position x1')
        ax.set_ylabel(f'{trace.joint_names[j]}\n(rad)')
        _mark_window(ax, window_start)
    panels[0].legend(loc='upper right', fontsize='small')
    figure.suptitle(title or 'Position tracking')
    return save(figure, path)


def plot_error(trace, path, window_start=None, title=''):
    """Tracking error e = x1 - yd per joint (rad), scaled to the evaluation window."""
    figure, panels = _joint_panels(trace.joint_names)
    t = trace.time
    error = trace.position - trace.reference[:, 0, :]
    te, e = envelope(t, error)
    for j, ax in enumerate(panels):
        ax.plot(te[:, j] if te.ndim == 2 else te, e[:, j], color='C3', linewidth=0.8)
        ax.axhline(0.0, color='0.8', linewidth=0.6)
        ax.set_ylabel(f'{trace.joint_names[j]}\ne (rad)')
        _mark_window(ax, window_start)
        _scale_to_window(ax, t, error[:, j], window_start)
    suffix = (f' (y axes scaled to t >= {window_start:g} s)' if window_start else '')
    figure.suptitle((title or 'Tracking error e = x1 - yd') + suffix)
    return save(figure, path)


def plot_command(trace, path, window_start=None, title=''):
    """Controller output u per joint (V)."""
    figure, panels = _joint_panels(trace.joint_names)
    tu, u = envelope(trace.time, trace.command)
    for j, ax in enumerate(panels):
        ax.plot(tu[:, j] if tu.ndim == 2 else tu, u[:, j], color='C2', linewidth=0.8)
        ax.set_ylabel(f'{trace.joint_names[j]}\nu (V)')
        _mark_window(ax, window_start)
    figure.suptitle(title or 'Controller output u')
    return save(figure, path)


def plot_disturbance(trace, path, channel, window_start=None, title=''):
    """Observer estimate against the true disturbance of one channel, per joint.

    Parameters
    ----------
    channel : {0, 1}
        0: D2 in rad/s², 1: D3 in A/s.
    """
    name, unit = CHANNELS[channel]
    figure, panels = _joint_panels(trace.joint_names)
    t = trace.time
    tt, truth = envelope(t, trace.true_disturbance[:, channel, :])
    estimate = trace.estimated_disturbance
    if estimate is not None:
        te, est = envelope(t, estimate[:, channel, :])
    for j, ax in enumerate(panels):
        ax.plot(tt[:, j] if tt.ndim == 2 else tt, truth[:, j], color='k', linewidth=1.0,
                label=f'true {name}')
        if estimate is not None:
            ax.plot(te[:, j] if te.ndim == 2 else te, est[:, j], color='C1', linestyle='--',
                    linewidth=1.0, label=f'estimate {name}_hat')
        ax.set_ylabel(f'{trace.joint_names[j]}\n{name} ({unit})')
        _mark_window(ax, window_start)
    panels[0].legend(loc='upper right', fontsize='small')
    what = 'NDO estimate and true disturbance' if estimate is not None else \
        'true disturbance (no observer in this run)'
    figure.suptitle(title or f'{what}, channel {name} ({unit})')
    return save(figure, path)


def plot_diagnostic(trace, path, index, window_start=None, title=''):
    """One of the controller's internal signals (trace.diagnostics[:, index]) per joint."""
    label = trace.diagnostic_labels[index] if index < len(trace.diagnostic_labels) \
        else f'signal {index}'
    description, unit = DIAGNOSTIC_TITLES.get(label, (label, ''))
    figure, panels = _joint_panels(trace.joint_names)
    t = trace.time
    values = trace.diagnostics[:, index, :]
    tv, v = envelope(t, values)
    for j, ax in enumerate(panels):
        ax.plot(tv[:, j] if tv.ndim == 2 else tv, v[:, j], color='C4', linewidth=0.8)
        ax.axhline(0.0, color='0.8', linewidth=0.6)
        ax.set_ylabel(f'{trace.joint_names[j]}\n{label}' + (f' ({unit})' if unit else ''))
        _mark_window(ax, window_start)
        if label.startswith('s'):
            _scale_to_window(ax, t, values[:, j], window_start)
    scaled = (f' (y axes scaled to t >= {window_start:g} s)'
              if window_start and label.startswith('s') else '')
    figure.suptitle((title or description) + scaled)
    return save(figure, path)


def task_plane(reference):
    """The two Cartesian axes along which the reference path spreads most.

    Parameters
    ----------
    reference : ndarray, shape (K, 3)
        Reference positions in m.

    Returns
    -------
    tuple of int
        Axis indices (0 = x, 1 = y, 2 = z), in increasing order.
    """
    spread = np.nanmax(reference, axis=0) - np.nanmin(reference, axis=0)
    return tuple(sorted(int(a) for a in np.argsort(spread)[-2:]))


def arm_labels(count, names=None):
    """Names of the end effectors: given, 'left'/'right' for two, else 'arm k'."""
    if names:
        return list(names)
    return ['left', 'right'] if count == 2 else [f'arm {k + 1}' for k in range(count)]


def plot_ee_path(time, position, reference, path, window_start=None, arm_names=None,
                 title=''):
    """End-effector path in the task plane against the reference, one panel per arm.

    Parameters
    ----------
    time : ndarray, shape (K,)
        s.
    position, reference : ndarray, shape (K, arms, 3)
        End-effector and reference positions in m.
    """
    arms = position.shape[1]
    labels = arm_labels(arms, arm_names)
    figure = Figure(figsize=(5.0 * arms, 5.0), dpi=DPI, layout='constrained')
    axes = figure.subplots(1, arms, squeeze=False)[0]
    for a, ax in enumerate(axes):
        plane = task_plane(reference[:, a, :])
        ref = decimate_uniform(reference[:, a, :])
        pos = decimate_uniform(position[:, a, :])
        ax.plot(ref[:, plane[0]], ref[:, plane[1]], color='k', linestyle='--', linewidth=1.0,
                label='reference')
        ax.plot(pos[:, plane[0]], pos[:, plane[1]], color='C0', linewidth=1.0,
                label='end effector')
        ax.plot(position[0, a, plane[0]], position[0, a, plane[1]], 'o', color='C0',
                markersize=4, label='start')
        ax.set_xlabel(f'{AXES[plane[0]]} (m)')
        ax.set_ylabel(f'{AXES[plane[1]]} (m)')
        ax.set_aspect('equal', adjustable='datalim')
        ax.set_title(labels[a])
        ax.legend(loc='best', fontsize='small')
    figure.suptitle(title or 'End-effector path in the task plane')
    return save(figure, path)


def plot_ee_error(time, position, reference, path, window_start=None, arm_names=None,
                  title=''):
    """End-effector position error in x, y, z (m) against time, one column per arm."""
    arms = position.shape[1]
    labels = arm_labels(arms, arm_names)
    figure = Figure(figsize=(6.0 * arms, 6.0), dpi=DPI, layout='constrained')
    axes = figure.subplots(3, arms, squeeze=False, sharex=True)
    error = position - reference
    for a in range(arms):
        for c in range(3):
            ax = axes[c, a]
            ax.plot(*envelope(time, error[:, a, c]), color=f'C{c}', linewidth=0.8)
            ax.axhline(0.0, color='0.8', linewidth=0.6)
            ax.set_ylabel(f'e{AXES[c]} (m)')
            _mark_window(ax, window_start)
            _scale_to_window(ax, time, error[:, a, c], window_start)
        axes[0, a].set_title(labels[a])
        axes[2, a].set_xlabel('t (s)')
    suffix = f' (y axes scaled to t >= {window_start:g} s)' if window_start else ''
    figure.suptitle((title or 'End-effector position error') + suffix)
    return save(figure, path)


# --- several runs --------------------------------------------------------------------------
def plot_fig3(pid, absmc, joint, path, labels=('PID + RC', 'ABSMC + NDO'), title=''):
    """The paper's Fig. 3 layout for one joint: (a), (b) tracking, (c), (d) outputs.

    Parameters
    ----------
    pid, absmc : Trace
        The PID + RC run and the ABSMC + NDO run.
    joint : str
        Joint name, present in both.
    """
    figure = Figure(figsize=(12.0, 7.0), dpi=DPI, layout='constrained')
    axes = figure.subplots(2, 2, sharex=True)
    for column, (trace, label) in enumerate(((pid, labels[0]), (absmc, labels[1]))):
        j = trace.joint_names.index(joint)
        letter_track, letter_u = 'ab'[column], 'cd'[column]
        ax = axes[0, column]
        tr, r = envelope(trace.time, trace.reference[:, 0, j])
        tq, q = envelope(trace.time, trace.position[:, j])
        ax.plot(tr, r, color='k', linestyle='--', linewidth=1.0, label='yd')
        ax.plot(tq, q, color='C0', linewidth=1.0, label='x1')
        ax.set_ylabel('position (rad)')
        ax.set_title(f'({letter_track}) {label}: tracking')
        ax.legend(loc='upper right', fontsize='small')
        ax = axes[1, column]
        tu, u = envelope(trace.time, trace.command[:, j])
        ax.plot(tu, u, color='C2', linewidth=0.8)
        ax.set_ylabel('u (V)')
        ax.set_xlabel('t (s)')
        ax.set_title(f'({letter_u}) {label}: controller output')
    figure.suptitle(title or f'Fig. 3 layout, {joint}')
    return save(figure, path)


def plot_overlay(runs, labels, joint_names, quantity, path, window_start=None, title=''):
    """One quantity of several runs overlaid, per joint.

    Parameters
    ----------
    runs : sequence of Trace
    labels : sequence of str
        Legend entry per run.
    joint_names : sequence of str
        Joints to draw (present in every run).
    quantity : {'error', 'command', 'position', 'd3_estimate_error'}
        e = x1 - yd (rad), u (V), x1 (rad), or D3 - D3_hat (A/s; runs without an
        observer are skipped).
    """
    units = {'error': 'e (rad)', 'command': 'u (V)', 'position': 'x1 (rad)',
             'd3_estimate_error': 'D3 - D3_hat (A/s)'}
    figure, panels = _joint_panels(list(joint_names))
    for j, (name, ax) in enumerate(zip(joint_names, panels)):
        window_values, all_values = [], []
        for r, (trace, label) in enumerate(zip(runs, labels)):
            k = trace.joint_names.index(name)
            if quantity == 'error':
                values = trace.position[:, k] - trace.reference[:, 0, k]
            elif quantity == 'command':
                values = trace.command[:, k]
            elif quantity == 'position':
                values = trace.position[:, k]
            else:
                if trace.estimated_disturbance is None:
                    continue
                values = (trace.true_disturbance[:, 1, k]
                          - trace.estimated_disturbance[:, 1, k])
            tv, v = envelope(trace.time, values)
            ax.plot(tv, v, color=f'C{r % 10}', linewidth=0.8, label=label)
            all_values.append(values)
            if window_start is not None:
                window_values.append(values[trace.time >= window_start])
        if quantity in ('error', 'd3_estimate_error') and window_values:
            _limit_to(ax, np.concatenate(window_values), np.concatenate(all_values))
        ax.set_ylabel(f'{name}\n{units[quantity]}')
        _mark_window(ax, window_start)
    panels[0].legend(loc='upper right', fontsize='small')
    figure.suptitle(title or quantity)
    return save(figure, path)
