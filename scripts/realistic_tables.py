"""Tables of docs/experiments.md, "Under the realistic profile", from sweep results.

Usage::

    python scripts/realistic_tables.py results/realistic/paper_sim/results.csv [...]

Prints, per configuration (controller and swept parameters), n and the mean with its 95 %
Student-t interval of max|e|, RMS e and TV(u)/s (worst joint; joint_1 on paper_sim), then
the paired ratios (geometric mean over seeds, 95 % interval) that the issue's targets name.
"""

import argparse
import math
import sys

from absmc_analysis import sweep_stats

METRICS = ('per_joint.joint_1.max_error', 'per_joint.joint_1.rms_error',
           'per_joint.joint_1.tv_u_per_s')
LABELS = ('max abs e (rad)', 'RMS e (rad)', 'TV(u)/s (V/s)')


def _cell(stats):
    if stats['mean'] is None:
        return '-'
    if stats['low'] is None:
        return f'{stats["mean"]:.3g}'
    return f'{stats["mean"]:.3g} [{stats["low"]:.3g}, {stats["high"]:.3g}]'


def _config(row, parameters):
    parts = [row['controller']] + [f'{p[len(sweep_stats.PARAM_PREFIX):]}={row[p]}'
                                   for p in parameters if row[p] not in ('', None)]
    return ', '.join(parts)


def interval_table(rows, columns):
    parameters = sweep_stats.parameter_columns(columns)
    groups = {}
    for row in rows:
        groups.setdefault(_config(row, parameters), []).append(row)
    lines = ['| configuration | n (not ok) | ' + ' | '.join(LABELS) + ' |',
             '|---|---|' + '---|' * len(LABELS)]
    for name, members in groups.items():
        good = [r for r in members if r['status'] == 'ok']
        stats = [sweep_stats.interval([r[m] for r in good if r.get(m) is not None])
                 for m in METRICS]
        lines.append(f'| {name} | {len(good)} ({len(members) - len(good)}) | '
                     + ' | '.join(_cell(s) for s in stats) + ' |')
    return lines, groups


def ratio(a_rows, b_rows, metric):
    """Geometric mean over common seeds of a / b and its 95 % interval."""
    b_by_seed = {r['seed']: r for r in b_rows if r['status'] == 'ok'}
    logs = [math.log(r[metric] / b_by_seed[r['seed']][metric]) for r in a_rows
            if r['status'] == 'ok' and r['seed'] in b_by_seed
            and r[metric] > 0 and b_by_seed[r['seed']][metric] > 0]
    stats = sweep_stats.interval(logs)
    if stats['mean'] is None:
        return '-'
    if stats['low'] is None:
        return f'{math.exp(stats["mean"]):.3g}'
    return (f'{math.exp(stats["mean"]):.3g} [{math.exp(stats["low"]):.3g}, '
            f'{math.exp(stats["high"]):.3g}] ({stats["n"]} seeds)')


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('tables', nargs='+', help='results.csv of sweeps')
    parser.add_argument('--ratio', nargs=3, action='append', default=[],
                        metavar=('A', 'B', 'METRIC'),
                        help='paired ratio A / B of a metric (configurations as printed)')
    args = parser.parse_args(argv)
    groups = {}
    for path in args.tables:
        rows, columns, _ = sweep_stats.read_table(path)
        lines, found = interval_table(rows, columns)
        groups.update(found)
        print(f'{path}:')
        print('\n'.join(lines))
        print()
    for a, b, metric in args.ratio:
        if a not in groups or b not in groups:
            print(f'realistic_tables: no configuration {a if a not in groups else b!r}',
                  file=sys.stderr)
            return 2
        print(f'{a} / {b}, {metric}: {ratio(groups[a], groups[b], metric)}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
