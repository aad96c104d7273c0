"""How a single-joint run's error sits against the one-sample sensor delay.

Usage (after ``source scripts/env.sh``)::

    python docs/tuning/paper_sim_realistic_floor.py results/realistic/paper_sim_six

Reads every ``cells/*/trace.npz`` of a sweep (with the ``metrics.json`` beside it, for the
evaluation window) and prints, per controller, the mean over its runs of the RMS over the
window, in rad, of:

- ``true``: q(k) - r(k), the truth against the reference (the metric of docs/experiments.md);
- ``ahead``: q(k) - r(k + 1), the truth against the reference one sample ahead;
- ``delay``: r(k + 1) - r(k), the sensor delay's floor for a controller that makes its
  measurement follow r(k).

With ``sensor.delay`` 1 the measurement is q_m(k) = q(k - 1) rounded to an encoder count, so
what the controller sees, q_m(k) - r(k), has the RMS of ``ahead`` (one index later) to
within that rounding: ``true`` below ``delay`` means the loop puts the truth, not the
measurement, on the reference.
"""

import json
from pathlib import Path
import sys

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'scripts'))
from realistic_tables import rms, trace_paths  # noqa: E402,I100 - a script, not a package


def decompose(trace, window):
    """{'true', 'ahead', 'delay'}: RMS values of joint 1 in rad over ``window`` (s, s)."""
    time, q, r = trace['time'], trace['position'][:, 0], trace['reference'][:, 0, 0]
    k = np.flatnonzero((time[:-1] >= window[0]) & (time[:-1] <= window[1]))
    return {'true': rms(q[k] - r[k]), 'ahead': rms(q[k] - r[k + 1]),
            'delay': rms(r[k + 1] - r[k])}


def main(argv):
    paths = trace_paths(argv, 'paper_sim_realistic_floor')
    rows = {}
    for path in paths:
        window = json.loads((path.parent / 'metrics.json').read_text())['window']
        with np.load(path) as trace:
            rows.setdefault(str(trace['controller']), []).append(decompose(trace, window))
    names = ('true', 'ahead', 'delay')
    print('| controller | runs | ' + ' | '.join(f'{name} (rad)' for name in names) + ' |')
    print('|---|---|' + '---|' * len(names))
    for controller, runs in rows.items():
        cells = [f'{np.mean([run[name] for run in runs]):.3g}' for name in names]
        print(f'| {controller} | {len(runs)} | ' + ' | '.join(cells) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
