"""Observer re-evaluation: a recorded run's states and applied voltages through a new NDO.

The nonlinear disturbance observer only reads the plant's state and the command applied
over each sample, so any recorded run can be fed to a fresh
:class:`ndo_observer.observer.NonlinearDisturbanceObserver` with other gains and its
estimates compared with the recorded ones and with the true disturbance. With the recorded
gains the replay reproduces the recorded estimate (the same arithmetic on the same floats):
this is what makes the comparison of gains meaningful.

Replay, as the observer node and the offline runner step it: at the first sample
``reset(x_0)`` and the estimate ``estimate(x_0)``; at every later sample k
``update(x_k, u_applied_k)``, where u_applied_k is the voltage applied over
[t_(k-1), t_k]: the /motor_states ``applied voltage`` row for a bag (what the graph's
observer used, also in realtime runs), the previous sample's command for a trace.

Usage::

    ros2 run absmc_analysis reevaluate RUN [--scenario NAME] [--gain-d2 L ...]
        [--gain-d3 L ...] [--evaluation-start S] [--out DIR]

The observer's model and the recorded gains come from the scenario (default: the one the
run names). Writes ``reevaluation.json`` (observer metrics with the recorded and the new
gains, and how closely the replay with the recorded gains matches the recorded estimate),
``estimates.npz`` and figures of D2 and D3.
"""

import argparse
import dataclasses
import json
from pathlib import Path
import sys

import numpy as np

from absmc_analysis import plots
from absmc_analysis.errors import AnalysisError
from absmc_common.errors import AbsmcError
from absmc_experiment.metrics import compute_metrics

PROG = 'reevaluate'
_OBSERVER_METRICS = ('ndo_rms_error_d2', 'ndo_rms_error_d3', 'ndo_rel_rms_d2',
                     'ndo_rel_rms_d3')


def applied_voltages(run):
    """The voltage applied over the sample before each sample, shape (K, n), in V.

    Parameters
    ----------
    run : absmc_analysis.runs.Run

    Returns
    -------
    ndarray, shape (K, n)
        Row k: u applied over [t_(k-1), t_k] (row 0: the value recorded with sample 0, 0 V
        for a trace).

    Raises
    ------
    AnalysisError
        When a bag's /motor_states does not cover the trace's samples.
    """
    trace = run.trace
    k, n = trace.command.shape
    if run.bag is not None:
        from absmc_analysis.bag_reader import TOPIC_MOTOR_STATES
        motor = run.bag[TOPIC_MOTOR_STATES].fields['data']
        motor = motor.reshape(motor.shape[0], -1)
        if motor.shape[0] < k or motor.shape[1] != 2 * n:
            raise AnalysisError(f'{TOPIC_MOTOR_STATES}: {motor.shape[0]} messages of '
                                f'{motor.shape[1]} values; expected {k} of {2 * n}')
        return motor[:k].reshape(k, 2, n)[:, 1, :]
    applied = np.zeros((k, n))
    applied[1:] = trace.command[:-1]
    return applied


def replay(observer, trace, applied):
    """Feed a run's states and applied voltages through an observer.

    Parameters
    ----------
    observer : NonlinearDisturbanceObserver
        For the trace's n joints; reset here.
    trace : Trace
        position (rad), velocity (rad/s), current (A) of K samples.
    applied : ndarray, shape (K, n)
        From :func:`applied_voltages`, in V.

    Returns
    -------
    ndarray, shape (K, 2, n)
        D_hat at every sample: D2 in rad/s², D3 in A/s.
    """
    q = np.asarray(trace.position, float)
    dq = np.asarray(trace.velocity, float)
    i = np.asarray(trace.current, float)
    applied = np.asarray(applied, float)
    count = q.shape[0]
    estimate = np.empty((count, 2, q.shape[1]))
    observer.reset(q[0], dq[0], i[0])
    estimate[0] = observer.estimate(dq[0], i[0])
    update = observer.update
    for k in range(1, count):
        estimate[k] = update(q[k], dq[k], i[k], applied[k])
    return estimate


def observer_values(values, gain_d2=None, gain_d3=None):
    """ndo_observer parameters with other gains.

    Parameters
    ----------
    values : dict
        Validated ndo_observer parameters (model, gains, sample_period).
    gain_d2, gain_d3 : sequence of float, optional
        New gains l2, l3 in 1/s (one value for every joint, or one per joint).
    """
    values = dict(values)
    if gain_d2 is not None:
        values['gain_d2'] = [float(v) for v in gain_d2]
    if gain_d3 is not None:
        values['gain_d3'] = [float(v) for v in gain_d3]
    return values


def build(values, joint_count):
    """The observer of ndo_observer parameters, errors as AnalysisError."""
    from ndo_observer.observer import build_observer
    try:
        return build_observer(values, joint_count)
    except AbsmcError as error:
        raise AnalysisError(f'observer: {error}') from None


def observer_metrics(trace, estimate, evaluation_start):
    """The observer metrics of compute_metrics for an estimate, per joint."""
    metrics = compute_metrics(dataclasses.replace(trace, estimated_disturbance=estimate),
                              evaluation_start)
    return {joint: {key: values[key] for key in _OBSERVER_METRICS}
            for joint, values in metrics['per_joint'].items()}


@dataclasses.dataclass
class Reevaluation:
    """Result of :func:`reevaluate`.

    Attributes
    ----------
    estimate : ndarray, shape (K, 2, n)
        The new observer's estimate (rad/s², A/s).
    reproduced : ndarray, shape (K, 2, n) or None
        The replay with the recorded gains (None when the gains are the recorded ones:
        then ``estimate`` is that replay).
    max_abs_difference : list of float or None
        Per channel, max |replay with the recorded gains - recorded estimate|, when the
        run recorded an estimate.
    gains, recorded_gains : ndarray, shape (2, n)
        l2 and l3 in 1/s.
    """

    estimate: np.ndarray
    reproduced: np.ndarray
    max_abs_difference: list
    gains: np.ndarray
    recorded_gains: np.ndarray


def reevaluate(run, recorded_values, gain_d2=None, gain_d3=None):
    """Replay a run through an observer with new gains, and with the recorded ones.

    Parameters
    ----------
    run : absmc_analysis.runs.Run
    recorded_values : dict
        The ndo_observer parameters the run was recorded with.
    gain_d2, gain_d3 : sequence of float, optional
        New gains in 1/s (default: the recorded ones).

    Returns
    -------
    Reevaluation
    """
    trace = run.trace
    n = len(trace.joint_names)
    applied = applied_voltages(run)
    recorded_observer = build(recorded_values, n)
    new_observer = build(observer_values(recorded_values, gain_d2, gain_d3), n)
    period = float(recorded_values['sample_period'])
    steps = np.diff(trace.time)
    if steps.size and abs(float(np.median(steps)) - period) > 1e-9:
        raise AnalysisError(f'the observer samples at {period} s, the run at '
                            f'{float(np.median(steps))} s')
    estimate = replay(new_observer, trace, applied)
    same = np.array_equal(new_observer.gains, recorded_observer.gains)
    reproduced = None if same else replay(recorded_observer, trace, applied)
    difference = None
    if trace.estimated_disturbance is not None:
        check = estimate if same else reproduced
        difference = [float(np.max(np.abs(check[:, c] - trace.estimated_disturbance[:, c])))
                      for c in range(2)]
    return Reevaluation(estimate, reproduced, difference, new_observer.gains,
                        recorded_observer.gains)


def write_results(run, result, out_dir, evaluation_start, scenario_name):
    """reevaluation.json, estimates.npz and the D2, D3 figures; return the document."""
    trace = run.trace
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    recorded = result.reproduced if result.reproduced is not None else result.estimate
    document = {
        'scenario': scenario_name,
        'controller': trace.controller,
        'source': run.kind,
        'run': str(run.path),
        'window': [evaluation_start, float(trace.time[-1])],
        'gains': {'gain_d2': result.gains[0].tolist(), 'gain_d3': result.gains[1].tolist()},
        'recorded_gains': {'gain_d2': result.recorded_gains[0].tolist(),
                           'gain_d3': result.recorded_gains[1].tolist()},
        'replay_max_abs_difference': (None if result.max_abs_difference is None else
                                      dict(zip(('d2', 'd3'), result.max_abs_difference))),
        'per_joint': {
            'recorded_gains': observer_metrics(trace, recorded, evaluation_start),
            'new_gains': observer_metrics(trace, result.estimate, evaluation_start),
        },
    }
    with open(out / 'reevaluation.json', 'w', encoding='utf-8') as stream:
        json.dump(document, stream, indent=2)
        stream.write('\n')
    arrays = {'time': trace.time, 'estimate': result.estimate, 'gains': result.gains,
              'recorded_gains': result.recorded_gains}
    if result.reproduced is not None:
        arrays['reproduced'] = result.reproduced
    np.savez_compressed(out / 'estimates.npz', **arrays)
    new = dataclasses.replace(trace, estimated_disturbance=result.estimate)
    labels = [f'l2 = {_gains_text(result.gains[0])}, l3 = {_gains_text(result.gains[1])}']
    for channel, (label, unit) in enumerate(plots.CHANNELS):
        plots.plot_disturbance(new, out / f'reevaluation_{label.lower()}.png', channel,
                               evaluation_start, f'NDO re-evaluated ({labels[0]} 1/s), '
                               f'{label} ({unit})')
    return document


def _gains_text(values):
    values = np.unique(values)
    return f'{values[0]:g}' if values.size == 1 else '[' + ', '.join(f'{v:g}' for v in
                                                                     values) + ']'


def main(argv=None):
    from absmc_analysis import runs

    parser = argparse.ArgumentParser(
        prog=PROG, description='Replay a recorded run through the NDO with other gains.')
    parser.add_argument('run', help='bag directory or .mcap, trace .npz, or results directory')
    parser.add_argument('--scenario', help='scenario the run was recorded with (default: '
                        'the one the run names): observer model and recorded gains')
    parser.add_argument('--gain-d2', type=float, nargs='+', metavar='L',
                        help='new l2 in 1/s (one, or one per joint)')
    parser.add_argument('--gain-d3', type=float, nargs='+', metavar='L',
                        help='new l3 in 1/s (one, or one per joint)')
    parser.add_argument('--evaluation-start', type=float, metavar='S',
                        help="observer metrics over t >= S s (default: the scenario's)")
    parser.add_argument('--out', help='output directory (default: <run>_reevaluation)')
    args = parser.parse_args(argv)
    try:
        run = runs.load_run(args.run)
        scenario = args.scenario or run.trace.scenario
        if not scenario:
            raise AnalysisError('the run names no scenario: give --scenario (the observer '
                                'model and the recorded gains come from it)')
        settings = runs.scenario_settings(scenario)
        start = (args.evaluation_start if args.evaluation_start is not None
                 else settings['evaluation_start'])
        result = reevaluate(run, settings['observer'], args.gain_d2, args.gain_d3)
        out = Path(args.out) if args.out else runs.default_out_dir(args.run, 'reevaluation')
        document = write_results(run, result, out, start, settings['name'])
    except AbsmcError as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return 2
    if result.max_abs_difference is not None:
        print(f'{PROG}: replay with the recorded gains: max |D_hat - recorded| = '
              f'{result.max_abs_difference[0]:.3g} rad/s^2 (D2), '
              f'{result.max_abs_difference[1]:.3g} A/s (D3)')
    for joint in run.trace.joint_names:
        old = document['per_joint']['recorded_gains'][joint]
        new = document['per_joint']['new_gains'][joint]
        print(f'{PROG}: {joint}: NDO rel. RMS error D3 {_percent(old["ndo_rel_rms_d3"])} '
              f'with the recorded gains, {_percent(new["ndo_rel_rms_d3"])} with the new; '
              f'D2 {_percent(old["ndo_rel_rms_d2"])} -> {_percent(new["ndo_rel_rms_d2"])}')
    print(f'{PROG}: wrote {out / "reevaluation.json"}, {out / "estimates.npz"} and figures')
    return 0


def _percent(value):
    return 'n/a' if value is None else f'{100 * value:.3f} %'


if __name__ == '__main__':
    sys.exit(main())
