#!/usr/bin/env python3
"""Networked control, measured offline: tracking against a command delay of d samples.

The drive applies the command of d samples ago (arm_sim's ``drive.command_delay``, an
integer number of samples, deterministic: the offline runner and a lockstep graph give the
same numbers), as a network between controller and plant would. For each controller and
delay the script runs the scenario offline and prints, per joint, the RMS and max tracking
error over the scenario's evaluation window and the voltage's total variation per second.
A run whose controller produces a non-finite command is reported as diverged. With
``--jitters``, each command also takes 0..J extra samples, drawn per command from the run's
seed (``drive.command_jitter``; the drive applies the newest command arrived), over
``--seeds`` seeds.

Usage (after ``source scripts/env.sh``)::

    python scripts/delay_study.py                          # paper_sim, absmc and pid_rc
    python scripts/delay_study.py --delays 0,1,2 --controllers absmc --json out.json
    python scripts/delay_study.py --delays 1 --jitters 0,1,2,4 --seeds 0,1,2
"""

import argparse
import json
import math
import sys
import time

from absmc_bringup import offline
from absmc_common.errors import AbsmcError
from absmc_experiment.scenario import Scenario

CONTROLLER_LABELS = {'absmc': 'ABSMC + NDO', 'pid_rc': 'PID + RC'}


def _integers(text):
    try:
        values = [int(item) for item in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r}: expected comma-separated integers')
    if any(value < 0 for value in values):
        raise argparse.ArgumentTypeError(f'{text!r}: delays are >= 0 samples')
    return values


def study(scenario_name, controllers, delays, jitters=(0,), seeds=(0,)):
    """Rows {controller, delay, jitter, seed, joint, rms_error, max_error, tv_u_per_s, ...}."""
    base = Scenario.load(scenario_name)
    rows = []
    cases = [(delay, jitter, seed) for delay in delays for jitter in jitters
             for seed in (seeds if jitter else seeds[:1])]
    for controller in controllers:
        for delay, jitter, seed in cases:
            scenario = base.with_overrides({'arm_sim': {
                'drive.command_delay': delay, 'drive.command_jitter': jitter, 'seed': seed}})
            case = {'controller': controller, 'delay': delay, 'jitter': jitter, 'seed': seed}
            try:
                trace = offline.run(scenario, controller)
            except AbsmcError as error:
                rows.append({**case, 'joint': None, 'diverged': str(error)})
                continue
            document = offline.metrics_document(trace, scenario, 'offline')
            validity = document.get('validity') or {'ok': True, 'reasons': []}
            for joint, metrics in document['per_joint'].items():
                finite = all(math.isfinite(metrics[key])
                             for key in ('rms_error', 'max_error', 'tv_u_per_s'))
                rows.append({**case, 'joint': joint,
                             'rms_error': metrics['rms_error'],
                             'max_error': metrics['max_error'],
                             'tv_u_per_s': metrics['tv_u_per_s'],
                             'valid': validity['ok'], 'reasons': validity['reasons'],
                             'diverged': None if finite else 'non-finite metrics'})
    return rows


def format_table(rows, period):
    lines = ['| controller | delay (samples) | jitter (samples) | seed | delay (ms) | joint '
             '| RMS e (rad) | max abs e (rad) | TV(u)/s (V/s) | valid |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for row in rows:
        label = CONTROLLER_LABELS.get(row['controller'], row['controller'])
        delay_ms = f'{row["delay"] * period * 1e3:g}'
        if row['diverged']:
            lines.append(f'| {label} | {row["delay"]} | {row["jitter"]} | {row["seed"]} | '
                         f'{delay_ms} | {row["joint"] or "-"} | '
                         f'diverged: {row["diverged"]} | | | |')
            continue
        lines.append(f'| {label} | {row["delay"]} | {row["jitter"]} | {row["seed"]} | '
                     f'{delay_ms} | {row["joint"]} | '
                     f'{row["rms_error"]:.3e} | {row["max_error"]:.3e} | '
                     f'{row["tv_u_per_s"]:.4g} | '
                     f'{"yes" if row["valid"] else "no: " + "; ".join(row["reasons"])} |')
    return '\n'.join(lines)


def plot(rows, period, path):
    """RMS and max error against the delay, one line per controller and joint (log y)."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot

    figure, axis = pyplot.subplots(figsize=(6, 4))
    kept = [row for row in rows if not row['diverged'] and not row['jitter']]
    for key in sorted({(row['controller'], row['joint']) for row in kept}):
        series = [row for row in kept if (row['controller'], row['joint']) == key]
        delays = [row['delay'] * period * 1e3 for row in series]
        label = f'{CONTROLLER_LABELS.get(key[0], key[0])}'
        for metric, style in (('rms_error', '-o'), ('max_error', '--s')):
            axis.semilogy(delays, [row[metric] for row in series], style,
                          label=f'{label}, {"RMS" if metric == "rms_error" else "max"}')
    axis.set_xlabel('command delay (ms)')
    axis.set_ylabel('tracking error (rad)')
    axis.grid(True, which='both', alpha=0.3)
    axis.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    pyplot.close(figure)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--scenario', default='paper_sim')
    parser.add_argument('--controllers', default='absmc,pid_rc',
                        help='comma-separated controller types')
    parser.add_argument('--delays', type=_integers, default=[0, 1, 2, 5, 10],
                        help='comma-separated command delays in samples')
    parser.add_argument('--jitters', type=_integers, default=[0],
                        help='comma-separated largest extra delays in samples (drawn per '
                        'command)')
    parser.add_argument('--seeds', type=_integers, default=[0],
                        help='comma-separated seeds of the jitter draws (jitter > 0 only)')
    parser.add_argument('--json', help='also write the rows to this file')
    parser.add_argument('--figure', help='also plot the errors against the delay (PNG)')
    args = parser.parse_args(argv)
    start = time.monotonic()
    try:
        period = Scenario.load(args.scenario).sample_period
        rows = study(args.scenario, args.controllers.split(','), args.delays, args.jitters,
                     args.seeds)
    except AbsmcError as error:
        print(f'delay_study: error: {error}', file=sys.stderr)
        return 2
    print(f'{args.scenario}, offline, command delay of d samples (Ts = {period * 1e3:g} ms),'
          f' {time.strftime("%Y-%m-%d")}, {time.monotonic() - start:.0f} s:')
    print(format_table(rows, period))
    if args.figure:
        plot(rows, period, args.figure)
    if args.json:
        with open(args.json, 'w') as stream:
            json.dump({'scenario': args.scenario, 'sample_period': period, 'rows': rows},
                      stream, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
