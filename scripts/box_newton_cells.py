#!/usr/bin/env python3
"""Newton's law for the carried box, evaluated on a sweep's cells from their trace.npz.

For each ok cell of the given controllers, the wrist forces' vertical sum F_z against
the load (box.mass of the cell's arm_sim plus the two hands, HAND_MASS each) times
(g + a_z), and against the weight over the holds of the hands' reference
(absmc_experiment.box_forces, the mass given, not fitted), as a share of the weight W;
then per controller the mean [95 % interval]; worst seed of each (docs/experiments.md,
"exp3_box_realistic")::

    python scripts/box_newton_cells.py results/realistic/exp3_box --controllers absmc pid_rc
"""

import argparse
import json
from pathlib import Path

import numpy as np

from absmc_analysis import sweep_stats
from absmc_experiment import box_forces
from absmc_experiment.metrics import Trace
from dual_arm_description.robot_model import HAND_MASS

# (column, label): the share of W in %, or a count share in %
COLUMNS = (('weight_max', 'per sample |F_z + W| max'),
           ('weight_over', 'samples > 5 % off W'),
           ('newton_max', 'per sample |F_z + m(g + a_z)| max'),
           ('newton_rms', 'its RMS'),
           ('newton_over', 'samples > 5 % off Newton'),
           ('hold_max', 'in the holds |F_z + W| max'),
           ('hold_over', 'hold samples > 5 % off W'),
           ('mass_fit', 'fitted mass (kg)'))


def evaluate(cell_dir):
    """One cell's figures: shares of W in %, the fitted mass in kg."""
    cell = json.loads((cell_dir / 'cell.json').read_text())
    parameters = cell['parameters']
    mass = float(parameters['arm_sim']['box.mass']) + 2.0 * HAND_MASS
    weight = mass * box_forces.GRAVITY
    trace = Trace.load(cell_dir / 'trace.npz')
    mask = trace.time >= parameters['experiment']['evaluation_start'] - 1e-12
    force = trace.wrist_wrench[:, :, 2].sum(axis=1)
    acceleration = box_forces.vertical_acceleration(trace.time, trace.box_pose[:, 2])
    valid = mask & np.isfinite(acceleration)
    newton = np.abs(force[valid] + mass * (box_forces.GRAVITY + acceleration[valid]))
    off = np.abs(force[mask] + weight)
    held = box_forces.hold_samples(trace) & mask
    hold = np.abs(force[held] + weight)
    metrics = box_forces.load_force_metrics(trace, mask, load_mass=mass)
    assert np.isclose(metrics['wrist_force_z_newton_residual_max_n'], newton.max())
    return cell, {
        'weight_max': 100 * off.max() / weight,
        'weight_over': 100 * np.mean(off > 0.05 * weight),
        'newton_max': 100 * newton.max() / weight,
        'newton_rms': 100 * np.sqrt(np.mean(newton ** 2)) / weight,
        'newton_over': 100 * np.mean(newton > 0.05 * weight),
        'hold_max': 100 * hold.max() / weight,
        'hold_over': 100 * np.mean(hold > 0.05 * weight),
        'mass_fit': metrics['load_mass_fit_kg'],
    }, mass, int(held.sum())


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('sweep', type=Path, help='a sweep output directory (with cells/)')
    parser.add_argument('--controllers', nargs='+', required=True)
    args = parser.parse_args(argv)
    rows = {}
    for path in sorted((args.sweep / 'cells').glob('*/cell.json')):
        if path.parent.name.startswith('.'):
            continue
        head = json.loads(path.read_text())
        if head.get('status') != 'ok' or head['controller'] not in args.controllers:
            continue
        cell, values, mass, held = evaluate(path.parent)
        rows.setdefault(cell['controller'], []).append((cell['seed'], values))
        print(f'{cell["controller"]:<8} seed {cell["seed"]}: m = {mass:g} kg, '
              f'{held} hold samples; ' + ', '.join(f'{key} {values[key]:.4g}'
                                                   for key, _ in COLUMNS))
    print('\nshare of W in % (mean [95 % interval]; worst seed):')
    for controller, seeds in rows.items():
        print(f'{controller} ({len(seeds)} seeds)')
        for key, label in COLUMNS:
            column = [values[key] for _, values in seeds]
            stats = sweep_stats.interval(column)
            # the fitted mass: its range; the shares: the worst seed
            last = (f'{min(column):.6g} to {max(column):.6g}' if key == 'mass_fit'
                    else f'{max(column):.4g}')
            print(f'  {label}: {stats["mean"]:.4g} [{stats["low"]:.4g}, '
                  f'{stats["high"]:.4g}]; {last}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
