"""Tracking, chattering, observer and effort metrics of a run (ROS-free, numpy only).

A run is a :class:`Trace`: arrays sampled at every control sample k. The metrics follow
section 5 of docs/control_law.md, computed over an evaluation window t >= window_start: per
joint always, per arm (end-effector position error in m) when the trace holds end-effector
positions and references (the dual arm on a Cartesian task).
"""

from dataclasses import dataclass, field

import numpy as np

from absmc_experiment import box_forces
from absmc_experiment.errors import ExperimentError

METRIC_UNITS = {
    'rms_error': 'rad',
    'max_error': 'rad',
    'itae': 'rad*s^2',
    'tv_u_per_s': 'V/s',
    'rms_du_dt': 'V/s',
    'max_abs_u': 'V',
    'rms_u': 'V',
    'ndo_rms_error_d2': 'rad/s^2',
    'ndo_rms_error_d3': 'A/s',
    'ndo_rel_rms_d2': '',
    'ndo_rel_rms_d3': '',
}

# Per-arm metrics (dual arm, Cartesian tasks): the end-effector position error |p - p_ref|
# in the arm's base frame. The disturbance metrics exist when disturbance windows are given.
ARM_METRIC_UNITS = {
    'ee_rms_error_m': 'm',
    'ee_max_error_m': 'm',
    'ee_peak_error_disturbed_m': 'm',
    'recovery_time_s': 's',
    'recovery_time_max_s': 's',
    'waypoint_errors_m': 'm',
    'waypoint_error_max_m': 'm',
    'waypoint_times_s': 's',
}
ARM_SIDES = ('left', 'right')
# Carried box (dual arm with box.mass > 0): the weld and the wrist sensors over the window.
BOX_METRIC_UNITS = {
    'weld_drift_max_m': 'm',
    'weld_angle_drift_max_rad': 'rad',
    'weld_force_max_n': 'N',
    'wrist_force_z_mean_n': 'N',
    'wrist_force_z_sum_mean_n': 'N',
    'wrist_force_z_sum_deviation_max_n': 'N',
    'wrist_force_z_share_max': '',
    'box_height_range_m': 'm',
    **box_forces.UNITS,     # Newton's law per sample (box_forces.load_force_metrics)
}


# Arrays every trace file holds (estimated_disturbance and diagnostics are optional).
_TRACE_KEYS = ('time', 'joint_names', 'position', 'velocity', 'current', 'reference',
               'command', 'true_disturbance', 'diagnostic_labels', 'scenario', 'controller')
# Optional arrays, saved and loaded when present.
_OPTIONAL_KEYS = ('estimated_disturbance', 'diagnostics', 'ee_position', 'ee_reference',
                  'wrist_wrench', 'box_pose', 'box_closure_wrench', 'box_closure_error',
                  'measured_position', 'measured_velocity', 'measured_current',
                  'applied_voltage')


@dataclass
class Trace:
    """One run, sample by sample. K samples, n joints.

    Attributes
    ----------
    time : ndarray, shape (K,)
        t_k in s.
    joint_names : list of str
        n names.
    position, velocity, current : ndarray, shape (K, n)
        x_k: rad, rad/s, A.
    reference : ndarray, shape (K, 4, n)
        yd and three derivatives (rad, rad/s, rad/s², rad/s³).
    command : ndarray, shape (K, n)
        u_k in V, computed from sample k and applied over [t_k, t_k+1].
    true_disturbance : ndarray, shape (K, 2, n)
        D2 (rad/s²) and D3 (A/s) at t_k.
    estimated_disturbance : ndarray, shape (K, 2, n) or None
        D_hat_k, or None when the controller uses no observer.
    diagnostics : ndarray, shape (K, m, n) or None
        The controller's internal signals, labelled by diagnostic_labels.
    ee_position : ndarray, shape (K, 2, 3) or None
        Dual arm: end-effector (tool flange) positions in m, rows left, right, each in its
        arm's base frame (``left_base``, ``right_base``).
    ee_reference : ndarray, shape (K, 2, 3) or None
        Cartesian tasks: the end-effector reference positions in m, same frames.
    wrist_wrench : ndarray, shape (K, 2, 6) or None
        Dual arm: the wrist force/torque sensors' wrenches (force N, torque N·m about the
        flange) in the world (torso) frame, rows left, right; from the last physics step.
    box_pose : ndarray, shape (K, 7) or None
        Carried box: position (m) and quaternion (x, y, z, w) of its centre in the world.
    box_closure_wrench : ndarray, shape (K, 6) or None
        Carried box: the weld's wrench on the right hand (force N, torque N·m about the
        right flange, world frame).
    box_closure_error : ndarray, shape (K, 2) or None
        Carried box: drift of the right hand's weld, position (m) and angle (rad).
    measured_position, measured_velocity, measured_current : ndarray, shape (K, n) or None
        What the sensors reported (rad, rad/s, A), what the observer and controller saw,
        when it differs from the truth (a realistic plant); position, velocity and current
        are then the true state, which the metrics evaluate. None with ideal sensors.
    applied_voltage : ndarray, shape (K, n) or None
        With measured_*: the voltage the drive applied over [t_k, t_k+1] in V (its supply,
        current limit and slew rate may make it differ from the command); NaN for the last
        sample, whose command is never applied.
    plant_status : dict or None
        The plant's counters at the end of the run (absmc_common.graph.PLANT_STATUS_LABELS),
        when known (the offline runner sets them); not saved with the trace.
    """

    time: np.ndarray
    joint_names: list
    position: np.ndarray
    velocity: np.ndarray
    current: np.ndarray
    reference: np.ndarray
    command: np.ndarray
    true_disturbance: np.ndarray
    estimated_disturbance: np.ndarray = None
    diagnostics: np.ndarray = None
    diagnostic_labels: list = field(default_factory=list)
    scenario: str = ''
    controller: str = ''
    ee_position: np.ndarray = None
    ee_reference: np.ndarray = None
    wrist_wrench: np.ndarray = None
    box_pose: np.ndarray = None
    box_closure_wrench: np.ndarray = None
    box_closure_error: np.ndarray = None
    measured_position: np.ndarray = None
    measured_velocity: np.ndarray = None
    measured_current: np.ndarray = None
    applied_voltage: np.ndarray = None
    plant_status: dict = None

    def save(self, path):
        """Write the trace as a compressed .npz file."""
        arrays = {key: getattr(self, key) for key in (
            'time', 'position', 'velocity', 'current', 'reference', 'command',
            'true_disturbance')}
        for key in _OPTIONAL_KEYS:
            if getattr(self, key) is not None:
                arrays[key] = getattr(self, key)
        np.savez_compressed(
            path, joint_names=np.array(self.joint_names),
            diagnostic_labels=np.array(self.diagnostic_labels, dtype=str),
            scenario=np.array(self.scenario), controller=np.array(self.controller), **arrays)

    @classmethod
    def load(cls, path):
        """Read a trace written by :meth:`save`."""
        try:
            data = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as error:
            raise ExperimentError(f'cannot read trace {str(path)!r}: {error}') from None
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ExperimentError(f'cannot read trace {str(path)!r}: not an .npz archive')
        with data:
            missing = [key for key in _TRACE_KEYS if key not in data.files]
            if missing:
                raise ExperimentError(f'cannot read trace {str(path)!r}: no array '
                                      + ', '.join(missing))
            optional = {key: data[key] for key in _OPTIONAL_KEYS if key in data}
            return cls(time=data['time'], joint_names=[str(n) for n in data['joint_names']],
                       position=data['position'], velocity=data['velocity'],
                       current=data['current'], reference=data['reference'],
                       command=data['command'], true_disturbance=data['true_disturbance'],
                       diagnostic_labels=[str(n) for n in data['diagnostic_labels']],
                       scenario=str(data['scenario']), controller=str(data['controller']),
                       **optional)


def _rms(values):
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else float('nan')


def _relative(error_rms, truth_rms):
    return error_rms / truth_rms if truth_rms > 0.0 else None


def compute_metrics(trace, window_start=5.0, window_end=None, disturbance_windows=(),
                    recovery_tolerance=1e-3, waypoint_holds=False):
    """Metrics per joint (and per arm) over ``window_start <= t <= window_end``.

    Parameters
    ----------
    trace : Trace
        The run.
    window_start : float
        Start of the evaluation window in s.
    window_end : float, optional
        End of the window in s (default: the last sample).
    disturbance_windows : sequence of float
        Per-arm metrics only: [start, end, start, end, ...] in s, the windows in which
        injected disturbances act (see :func:`arm_metrics`).
    recovery_tolerance : float
        Per-arm metrics only: end-effector error in m under which an arm has recovered.
    waypoint_holds : bool
        Per-arm metrics only: also the error over every hold of the reference (waypoints).

    Returns
    -------
    dict
        ``{'window': [start, end], 'per_joint': {name: {metric: value}}}``; units in
        METRIC_UNITS. Observer metrics are None without an observer; relative observer
        errors are None where the true disturbance is zero. When the trace holds
        end-effector positions and references, also ``'per_arm': {'left': {...},
        'right': {...}}`` (units in ARM_METRIC_UNITS, :func:`arm_metrics`); with a carried
        box, ``'box': {...}`` (units in BOX_METRIC_UNITS, :func:`box_metrics`).

    Raises
    ------
    ExperimentError
        When the window holds fewer than two samples.
    """
    t = np.asarray(trace.time, float)
    end = t[-1] if window_end is None else window_end
    mask = (t >= window_start - 1e-12) & (t <= end + 1e-12)
    if np.count_nonzero(mask) < 2:
        raise ExperimentError(
            f'evaluation window [{window_start}, {end}] s holds fewer than two samples of a '
            f'run spanning [{t[0] if t.size else "?"}, {t[-1] if t.size else "?"}] s')
    tw = t[mask]
    duration = float(tw[-1] - tw[0])
    dt = np.diff(tw)
    sample_period = float(np.median(dt))
    per_joint = {}
    for j, name in enumerate(trace.joint_names):
        error = trace.position[mask, j] - trace.reference[mask, 0, j]
        u = trace.command[mask, j]
        du = np.diff(u)
        metrics = {
            'rms_error': _rms(error),
            'max_error': float(np.max(np.abs(error))),
            'itae': float(np.sum(tw * np.abs(error)) * sample_period),
            'tv_u_per_s': float(np.sum(np.abs(du)) / duration),
            'rms_du_dt': _rms(du / dt),
            'max_abs_u': float(np.max(np.abs(u))),
            'rms_u': _rms(u),
        }
        for c, channel in ((0, 'd2'), (1, 'd3')):
            if trace.estimated_disturbance is None:
                metrics[f'ndo_rms_error_{channel}'] = None
                metrics[f'ndo_rel_rms_{channel}'] = None
                continue
            truth = trace.true_disturbance[mask, c, j]
            error_rms = _rms(truth - trace.estimated_disturbance[mask, c, j])
            metrics[f'ndo_rms_error_{channel}'] = error_rms
            metrics[f'ndo_rel_rms_{channel}'] = _relative(error_rms, _rms(truth))
        per_joint[name] = metrics
    result = {'window': [float(tw[0]), float(tw[-1])], 'per_joint': per_joint}
    if trace.ee_position is not None and trace.ee_reference is not None:
        result['per_arm'] = arm_metrics(trace, mask, disturbance_windows, recovery_tolerance,
                                        waypoint_holds)
    if trace.box_pose is not None and trace.wrist_wrench is not None:
        result['box'] = box_metrics(trace, mask)
    return result


def box_metrics(trace, mask):
    """The carried box over the window: weld drift and force, wrist vertical forces.

    Returns
    -------
    dict
        ``weld_drift_max_m``, ``weld_angle_drift_max_rad`` (largest drift of the right
        hand's weld), ``weld_force_max_n`` (largest weld force), ``wrist_force_z_mean_n``
        ([left, right] mean vertical force of the wrist sensors, world frame: the hand, and
        what it holds, pulling the arm down is negative), ``wrist_force_z_sum_mean_n``,
        ``wrist_force_z_sum_deviation_max_n`` (largest |sum(t) - its mean|: with the mean
        the weight carried, the worst sample's departure from it), ``wrist_force_z_share_max``
        (the larger arm's share of the mean sum; 0.5 is an equal split),
        ``box_height_range_m`` ([lowest, highest] box centre height relative to t = 0) and
        the per-sample Newton's-law keys of :func:`box_forces.load_force_metrics`.
    """
    vertical = np.asarray(trace.wrist_wrench, float)[mask][:, :, 2]
    height = np.asarray(trace.box_pose, float)[:, 2] - float(trace.box_pose[0, 2])
    total = vertical.sum(axis=1)
    means = vertical.mean(axis=0)
    result = {
        'wrist_force_z_mean_n': [float(v) for v in means],
        'wrist_force_z_sum_mean_n': float(total.mean()),
        'wrist_force_z_sum_deviation_max_n': float(np.max(np.abs(total - total.mean()))),
        'wrist_force_z_share_max': (float(np.max(means / total.mean()))
                                    if total.mean() != 0.0 else None),
        'box_height_range_m': [float(height[mask].min()), float(height[mask].max())],
    }
    if trace.box_closure_error is not None:
        result['weld_drift_max_m'] = float(np.max(trace.box_closure_error[mask, 0]))
        result['weld_angle_drift_max_rad'] = float(np.max(trace.box_closure_error[mask, 1]))
    if trace.box_closure_wrench is not None:
        result['weld_force_max_n'] = float(np.max(np.linalg.norm(
            trace.box_closure_wrench[mask, :3], axis=1)))
    result.update(box_forces.load_force_metrics(trace, mask))
    return result


def ee_error(trace):
    """End-effector position error norms |p - p_ref| in m, shape (K, 2), columns left, right.

    Raises
    ------
    ExperimentError
        When the trace has no end-effector positions or references.
    """
    if trace.ee_position is None or trace.ee_reference is None:
        raise ExperimentError('the trace holds no end-effector positions and references')
    return np.linalg.norm(np.asarray(trace.ee_position, float)
                          - np.asarray(trace.ee_reference, float), axis=-1)


def _windows(disturbance_windows):
    values = [float(v) for v in disturbance_windows]
    if len(values) % 2:
        raise ExperimentError(f'disturbance windows must be [start, end] pairs, got {values}')
    pairs = list(zip(values[0::2], values[1::2]))
    for start, end in pairs:
        if end < start:
            raise ExperimentError(f'disturbance window [{start}, {end}] s ends before it starts')
    return pairs


def recovery_times(time, error, changes, tolerance, end=None):
    """Time after each change until the error is under tolerance and stays so.

    Parameters
    ----------
    time : ndarray, shape (K,)
        t_k in s.
    error : ndarray, shape (K,)
        Error (any unit, the tolerance's).
    changes : sequence of float
        Change times in s, ascending; each is followed until the next change (or end).
    tolerance : float
        The error counts as recovered while error < tolerance.
    end : float, optional
        Last time considered in s (default: the last sample).

    Returns
    -------
    list of float or None
        Per change: t_r - t_c in s, t_r the first sample time after which (inclusive) the
        error stays under the tolerance until the next change; 0.0 when it never leaves
        it; None when it is still above the tolerance when the next change (or the end)
        comes.
    """
    time = np.asarray(time, float)
    error = np.asarray(error, float)
    last = time[-1] if end is None else end
    changes = list(changes)
    result = []
    for index, change in enumerate(changes):
        inside = (time >= change - 1e-12) & (time <= last + 1e-12)
        if index + 1 < len(changes):
            inside &= time < changes[index + 1] - 1e-12
        t = time[inside]
        if t.size == 0:
            result.append(None)
            continue
        above = np.flatnonzero(error[inside] >= tolerance)
        if above.size == 0:
            result.append(0.0)
        elif above[-1] == t.size - 1:
            result.append(None)
        else:
            result.append(float(t[above[-1] + 1] - change))
    return result


def reference_holds(time, reference, minimum=0.05):
    """Time spans in which a Cartesian reference stands still.

    Parameters
    ----------
    time : ndarray, shape (K,)
        t_k in s.
    reference : ndarray, shape (K, ...)
        The reference (for example (K, 2, 3) hand positions in m).
    minimum : float
        Shortest span in s that counts as a hold.

    Returns
    -------
    list of (float, float)
        [start, end] in s of every hold: consecutive samples with an unchanged reference
        (to 1e-12 m).
    """
    time = np.asarray(time, float)
    flat = np.asarray(reference, float).reshape(len(time), -1)
    still = np.all(np.abs(np.diff(flat, axis=0)) <= 1e-12, axis=1)   # sample k -> k + 1
    holds = []
    k = 0
    while k < still.size:
        if not still[k]:
            k += 1
            continue
        start = k
        while k < still.size and still[k]:
            k += 1
        if time[k] - time[start] >= minimum - 1e-12:
            holds.append((float(time[start]), float(time[k])))
    return holds


def arm_metrics(trace, mask, disturbance_windows=(), recovery_tolerance=1e-3,
                waypoint_holds=False):
    """End-effector metrics per arm: RMS and max of |p - p_ref| over the window.

    Parameters
    ----------
    trace : Trace
        With ee_position and ee_reference.
    mask : ndarray of bool, shape (K,)
        The evaluation window's samples.
    disturbance_windows : sequence of float
        [start, end, ...] in s. When given: ``ee_peak_error_disturbed_m``, the peak error
        over the samples inside any window (and the evaluation window), and
        ``recovery_time_s``, one value per change (every start and end, in time order,
        from :func:`recovery_times`) with ``recovery_time_max_s`` (None if any is None).
    recovery_tolerance : float
        In m.
    waypoint_holds : bool
        Also ``waypoint_times_s`` ([start, end] of every hold of the reference inside the
        evaluation window, :func:`reference_holds`), ``waypoint_errors_m`` (the largest
        error over each) and ``waypoint_error_max_m``.

    Returns
    -------
    dict
        ``{'left': {metric: value}, 'right': {...}}``, units in ARM_METRIC_UNITS.
    """
    error = ee_error(trace)
    t = np.asarray(trace.time, float)
    pairs = _windows(disturbance_windows)
    changes = sorted({v for pair in pairs for v in pair})
    holds = []
    if waypoint_holds:
        window = t[mask]
        for start, end in reference_holds(t, trace.ee_reference):
            start, end = max(start, window[0]), min(end, window[-1])
            if end > start:
                holds.append((start, end))
    result = {}
    for column, side in enumerate(ARM_SIDES):
        e = error[:, column]
        metrics = {'ee_rms_error_m': _rms(e[mask]), 'ee_max_error_m': float(np.max(e[mask]))}
        if pairs:
            inside = np.zeros(t.size, bool)
            for start, end in pairs:
                inside |= (t >= start - 1e-12) & (t <= end + 1e-12)
            inside &= mask
            metrics['ee_peak_error_disturbed_m'] = (
                float(np.max(e[inside])) if np.any(inside) else None)
            times = recovery_times(t[mask], e[mask], changes, recovery_tolerance)
            metrics['recovery_time_s'] = times
            metrics['recovery_time_max_s'] = (
                None if any(v is None for v in times) else float(max(times, default=0.0)))
        if waypoint_holds:
            errors = [float(np.max(e[(t >= start - 1e-12) & (t <= end + 1e-12)]))
                      for start, end in holds]
            metrics['waypoint_times_s'] = [[start, end] for start, end in holds]
            metrics['waypoint_errors_m'] = errors
            metrics['waypoint_error_max_m'] = max(errors) if errors else None
        result[side] = metrics
    return result


def injected_estimate_error(trace, baseline, joint, injected, start, end):
    """Relative RMS error of the NDO's estimate of an injected disturbance.

    The estimated injected part is D2_hat(trace) - D2_hat(baseline), the baseline being the
    same run without that disturbance, compared with the injected value (for a torque tau
    on a joint: D2 = tau/Mt_nominal) over start <= t <= end.

    Parameters
    ----------
    trace, baseline : Trace
        Runs with an observer, same time samples.
    joint : str
        Joint name.
    injected : float or ndarray, shape (K,)
        The injected D2 in rad/s².
    start, end : float
        Comparison window in s.

    Returns
    -------
    float
        RMS(estimate - injected) / RMS(injected) over the window.
    """
    if trace.estimated_disturbance is None or baseline.estimated_disturbance is None:
        raise ExperimentError('both runs need an observer estimate')
    if trace.time.shape != baseline.time.shape or not np.allclose(trace.time, baseline.time):
        raise ExperimentError('the run and its baseline must have the same samples')
    j = trace.joint_names.index(joint)
    t = np.asarray(trace.time, float)
    mask = (t >= start - 1e-12) & (t <= end + 1e-12)
    estimate = (trace.estimated_disturbance[:, 0, j]
                - baseline.estimated_disturbance[:, 0, j])[mask]
    injected = np.broadcast_to(np.asarray(injected, float), t.shape)[mask]
    truth_rms = _rms(injected)
    if not truth_rms > 0.0:
        raise ExperimentError('the injected disturbance is zero over the window')
    return _rms(estimate - injected) / truth_rms


def format_summary(document):
    """The headline figures of a metrics document, a line per joint (and arm, and box)."""
    lines = []
    tag = ' (bag)' if document.get('source') == 'bag' else ''
    for name, m in document['per_joint'].items():
        ndo = m['ndo_rel_rms_d3']
        ndo_text = 'n/a' if ndo is None else f'{100 * ndo:.2f} %'
        lines.append(
            f'{document["scenario"]} {document["controller"]} {name}{tag}: '
            f'max|e| {m["max_error"]:.3e} rad, RMS e {m["rms_error"]:.3e} rad, '
            f'TV(u)/s {m["tv_u_per_s"]:.3g} V/s, max|u| {m["max_abs_u"]:.3g} V, '
            f'NDO D3 rel. RMS error {ndo_text}')
    for side, m in document.get('per_arm', {}).items():
        text = (f'{document["scenario"]} {document["controller"]} {side} end effector: '
                f'RMS {1e3 * m["ee_rms_error_m"]:.3f} mm, max {1e3 * m["ee_max_error_m"]:.3f} mm')
        if m.get('ee_peak_error_disturbed_m') is not None:
            times = ', '.join('-' if v is None else f'{v:.3f}' for v in m['recovery_time_s'])
            text += (f', peak in the disturbance windows '
                     f'{1e3 * m["ee_peak_error_disturbed_m"]:.3f} mm, recovery times {times} s')
        if m.get('waypoint_error_max_m') is not None:
            text += (f', largest error over the {len(m["waypoint_errors_m"])} waypoint holds '
                     f'{1e3 * m["waypoint_error_max_m"]:.3f} mm')
        lines.append(text)
    box = document.get('box')
    if box:
        left, right = box['wrist_force_z_mean_n']
        lines.append(
            f'{document["scenario"]} {document["controller"]} box: wrist vertical forces '
            f'{left:.3f} N left, {right:.3f} N right (sum {box["wrist_force_z_sum_mean_n"]:.3f} '
            f'N), weld drift max {box.get("weld_drift_max_m", float("nan")):.2e} m, weld force '
            f'max {box.get("weld_force_max_n", float("nan")):.2f} N')
    return '\n'.join(lines)
