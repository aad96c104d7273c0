"""The README's comparison table: every controller on one scenario, offline, as Markdown.

Runs the scenario once per controller with the offline runner (about 7 s per 20 s run) and
prints one row per controller with max|e|, RMS e, TV(u)/s, max|u| and the NDO's relative
RMS error on D3, over the scenario's evaluation window, then the ratios the comparison
rests on (ABSMC's RMS error against the others', the others' TV(u)/s against ABSMC's).

Usage::

    python -m absmc_bringup.paper_table [--scenario paper_sim] [--out DIR]
"""

import argparse
from pathlib import Path
import sys

from absmc_bringup.offline import metrics_document, run, write_results
from absmc_common.errors import AbsmcError
from absmc_controller.controllers import CONTROLLER_TYPES
from absmc_experiment.scenario import Scenario

LABELS = {
    'absmc': 'ABSMC + NDO',
    'absmc_no_ndo': 'ABSMC, no NDO (sat)',
    'smc_sign': 'back-stepping SMC, sgn, no NDO',
    'pid_rc': 'PID + repetitive control',
    'super_twisting': 'super-twisting SMC, no NDO',
    'adrc': 'ADRC (linear ESO)',
}

COLUMNS = (
    ('max_error', 'max abs e (rad)', '{:.2e}'),
    ('rms_error', 'RMS e (rad)', '{:.2e}'),
    ('tv_u_per_s', 'TV(u)/s (V/s)', '{:.3g}'),
    ('max_abs_u', 'max abs u (V)', '{:.3g}'),
    ('ndo_rel_rms_d3', 'NDO D3 rel. RMS error', '{:.2%}'),
    # 'n/a' for the controllers without observer.
)


def collect(scenario, controllers=CONTROLLER_TYPES, out_dir=None):
    """Run the scenario once per controller.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    controllers : sequence of str
        Controller names, in table order.
    out_dir : path-like, optional
        When given, each run's metrics.json and trace.npz go to ``out_dir/<controller>``.

    Returns
    -------
    dict
        Controller name -> metrics document (see :func:`absmc_bringup.offline.run`).
    """
    documents = {}
    for name in controllers:
        trace = run(scenario, name)
        if out_dir is None:
            documents[name] = metrics_document(trace, scenario, 'offline')
        else:
            documents[name] = write_results(trace, scenario, Path(out_dir) / name)
    return documents


def _cell(value, form):
    return 'n/a' if value is None else form.format(value)


def format_table(documents):
    """Markdown table, one row per controller and joint, plus the headline ratios."""
    multi_joint = any(len(d['per_joint']) > 1 for d in documents.values())
    header = ['controller'] + (['joint'] if multi_joint else []) + [c[1] for c in COLUMNS]
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    for name, document in documents.items():
        for joint, metrics in document['per_joint'].items():
            row = [LABELS.get(name, name)] + ([joint] if multi_joint else [])
            row += [_cell(metrics[key], form) for key, _, form in COLUMNS]
            lines.append('| ' + ' | '.join(row) + ' |')
    first = next(iter(documents.values()))
    start, end = first['window']
    lines.append('')
    lines.append(f'Scenario {first["scenario"]}, offline runner, window {start:g} s <= t <= '
                 f'{end:g} s, Ts = {first["sample_period"] * 1e3:g} ms.')
    if 'absmc' in documents:
        reference = documents['absmc']['per_joint']
        for name, document in documents.items():
            if name == 'absmc':
                continue
            for joint, metrics in document['per_joint'].items():
                base = reference[joint]
                where = f' ({joint})' if multi_joint else ''
                rms_ratio = metrics['rms_error'] / base['rms_error']
                tv_ratio = metrics['tv_u_per_s'] / base['tv_u_per_s']
                lines.append(f'{LABELS.get(name, name)}{where} against ABSMC + NDO: RMS e '
                             f'{rms_ratio:#.3g}x, TV(u)/s {tv_ratio:#.3g}x.')
    return '\n'.join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='paper_table', description='Print the figures of the controllers as Markdown.')
    parser.add_argument('--scenario', default='paper_sim',
                        help='built-in scenario name or a path (default paper_sim)')
    parser.add_argument('--controllers', nargs='+', choices=CONTROLLER_TYPES,
                        default=list(CONTROLLER_TYPES), help='rows, in order')
    parser.add_argument('--out', help='also write each run to OUT/<controller>/')
    args = parser.parse_args(argv)
    try:
        scenario = Scenario.load(args.scenario)
        documents = collect(scenario, args.controllers, args.out)
    except AbsmcError as error:
        print(f'paper_table: error: {error}', file=sys.stderr)
        return 2
    print(format_table(documents))
    return 0


if __name__ == '__main__':
    sys.exit(main())
