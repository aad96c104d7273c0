"""Tracking, chattering, observer and effort metrics of a run (ROS-free, numpy only).

A run is a :class:`Trace`: arrays sampled at every control sample k. The metrics follow
section 5 of the spec and are computed over an evaluation window t >= window_start.
"""

from dataclasses import dataclass, field

import numpy as np

from absmc_analysis.errors import AnalysisError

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


# Arrays every trace file holds (estimated_disturbance and diagnostics are optional).
_TRACE_KEYS = ('time', 'joint_names', 'position', 'velocity', 'current', 'reference',
               'command', 'true_disturbance', 'diagnostic_labels', 'scenario', 'controller')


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

    def save(self, path):
        """Write the trace as a compressed .npz file."""
        arrays = {key: getattr(self, key) for key in (
            'time', 'position', 'velocity', 'current', 'reference', 'command',
            'true_disturbance')}
        if self.estimated_disturbance is not None:
            arrays['estimated_disturbance'] = self.estimated_disturbance
        if self.diagnostics is not None:
            arrays['diagnostics'] = self.diagnostics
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
            raise AnalysisError(f'cannot read trace {str(path)!r}: {error}') from None
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise AnalysisError(f'cannot read trace {str(path)!r}: not an .npz archive')
        with data:
            missing = [key for key in _TRACE_KEYS if key not in data.files]
            if missing:
                raise AnalysisError(f'cannot read trace {str(path)!r}: no array '
                                    + ', '.join(missing))
            optional = {key: data[key] for key in ('estimated_disturbance', 'diagnostics')
                        if key in data}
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


def compute_metrics(trace, window_start=5.0, window_end=None):
    """Metrics per joint over ``window_start <= t <= window_end``.

    Parameters
    ----------
    trace : Trace
        The run.
    window_start : float
        Start of the evaluation window in s.
    window_end : float, optional
        End of the window in s (default: the last sample).

    Returns
    -------
    dict
        ``{'window': [start, end], 'per_joint': {name: {metric: value}}}``; units in
        METRIC_UNITS. Observer metrics are None without an observer; relative observer
        errors are None where the true disturbance is zero.

    Raises
    ------
    AnalysisError
        When the window holds fewer than two samples.
    """
    t = np.asarray(trace.time, float)
    end = t[-1] if window_end is None else window_end
    mask = (t >= window_start - 1e-12) & (t <= end + 1e-12)
    if np.count_nonzero(mask) < 2:
        raise AnalysisError(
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
    return {'window': [float(tw[0]), float(tw[-1])], 'per_joint': per_joint}
