"""What a dual-arm run's end-effector error is made of: the sensor delay, quantisation, the rest.

Usage (after ``source scripts/env.sh``)::

    python docs/tuning/dual_arm_realistic_floor.py results/realistic/exp1_circle_tuned

Reads every ``cells/*/trace.npz`` of a sweep (or the trace.npz files given) and prints, per
controller, the mean over its runs of, per arm, over the evaluation window (t >= 1 s):

- ``ee``: the EE RMS error |p(k) - p_ref(k)| (the metric of docs/experiments.md);
- ``ahead``: |p(k) - p_ref(k + 1)|, the error against the reference one sample ahead. The
  realistic sensors deliver sample k - 1 at k, so a controller that makes its measurement
  follow p_ref(k) puts the true hand one sample ahead of it, |v_ref| * Ts behind nothing:
  ``ahead`` is the part of the error that is not that delay;
- ``delay``: RMS |p_ref(k + 1) - p_ref(k)|, the floor a controller that does not predict
  across the delay cannot go below (``ee`` ~ sqrt(delay^2 + ahead^2) when the two are
  uncorrelated);
- ``quant``: RMS |FK(q_meas(k + 1)) - FK(q(k))|, the encoders' quantisation in EE terms
  (the measurement one sample later is the true position of k, rounded to a count).

All in mm.
"""

from pathlib import Path
import sys

import numpy as np

from trajectory_gen.kinematics import DualArmKinematics

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / 'scripts'))
from realistic_tables import rms, trace_paths  # noqa: E402,I100 - a script, not a package

SIDES = ('left', 'right')
PER_ARM = 7
WINDOW_START = 1.0


def decompose(trace, kinematics):
    """{'ee', 'ahead', 'delay', 'quant'}: per-arm lists of RMS values in m."""
    in_window = trace['time'][:-1] >= WINDOW_START
    p, ref = trace['ee_position'], trace['ee_reference']
    q, measured = trace['position'], trace['measured_position']
    parts = {name: [] for name in ('ee', 'ahead', 'delay', 'quant')}
    for a, side in enumerate(SIDES):
        joints = slice(a * PER_ARM, (a + 1) * PER_ARM)
        parts['ee'].append(rms(np.linalg.norm(p[:-1, a] - ref[:-1, a], axis=1)[in_window]))
        parts['ahead'].append(rms(np.linalg.norm(p[:-1, a] - ref[1:, a], axis=1)[in_window]))
        parts['delay'].append(rms(np.linalg.norm(ref[1:, a] - ref[:-1, a],
                                                 axis=1)[in_window]))
        steps = np.flatnonzero(in_window)
        quant = [kinematics.forward(side, measured[k + 1, joints])[0]
                 - kinematics.forward(side, q[k, joints])[0] for k in steps]
        parts['quant'].append(rms(np.linalg.norm(np.array(quant), axis=1)))
    return parts


def main(argv):
    paths = trace_paths(argv, 'dual_arm_realistic_floor')
    kinematics = DualArmKinematics()
    rows = {}
    for path in paths:
        with np.load(path) as trace:
            controller = str(trace['controller'])
            rows.setdefault(controller, []).append(decompose(trace, kinematics))
    names = ('ee', 'ahead', 'delay', 'quant')
    print('| controller | runs | ' + ' | '.join(
        f'{name} {side} (mm)' for name in names for side in SIDES) + ' |')
    print('|---|---|' + '---|' * 8)
    for controller, runs in rows.items():
        cells = [f'{1e3 * np.mean([run[name][a] for run in runs]):.4f}'
                 for name in names for a in range(2)]
        print(f'| {controller} | {len(runs)} | ' + ' | '.join(cells) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
