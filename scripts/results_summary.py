"""Summary table of a reproduce_paper.sh results directory (scenario x controller), Markdown.

    python scripts/results_summary.py results/

Per run: the worst joint's RMS and max tracking error, TV(u)/s and, for Cartesian runs, the
worse arm's end-effector RMS error, from each run's metrics.json (computed from its bag).
"""

import json
from pathlib import Path
import sys

CONTROLLERS = ('absmc', 'absmc_no_ndo', 'smc_sign', 'pid_rc')


def row(metrics):
    joints = metrics['per_joint'].values()
    worst_rms = max(m['rms_error'] for m in joints)
    worst_max = max(m['max_error'] for m in joints)
    worst_tv = max(m['tv_u_per_s'] for m in joints)
    arms = metrics.get('per_arm')
    ee = (f'{max(a["ee_rms_error_m"] for a in arms.values()) * 1e6:.3g}' if arms else '')
    return f'{worst_rms:.3g} | {worst_max:.3g} | {worst_tv:.3g} | {ee}'


def main(root):
    root = Path(root)
    print('| scenario | controller | worst joint RMS e (rad) | worst joint max abs e (rad) | '
          'worst TV(u)/s (V/s) | worse arm EE RMS e (um) |')
    print('|---|---|---|---|---|---|')
    for scenario in sorted(p for p in root.iterdir() if p.is_dir()):
        for controller in CONTROLLERS:
            path = scenario / controller / 'metrics.json'
            if path.exists():
                metrics = json.loads(path.read_text())
                print(f'| {scenario.name} | {controller} | {row(metrics)} |')
            elif (scenario / controller).exists():
                print(f'| {scenario.name} | {controller} | failed | | | |')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else 'results'))
