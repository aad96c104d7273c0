#!/usr/bin/env python3
"""A dual-arm box sweep with the conditioning of every weld solve logged.

Runs ``ros2 run absmc_bringup sweep SPEC --out DIR --workers 0`` in this process with
:meth:`arm_sim.dual_arm_plant.DualArmPlant._constrain_rows` observed (its result untouched,
so the cells are the sweep's own, bit for bit): for every solve of the weld's and the held
joints' rows, the ratio of the smallest to the largest singular value of
rows (M + A)^-1 rows^T, the number of held joints and the weld wrench's largest component
(N or N·m). Each cell's log goes to ``DIR/weld_rows/<hash>.npy`` (columns: held, wrench,
ratio); a cell already done is not rerun and keeps the log it has, if any. Then, for every
cell with a log, the solves per band of the ratio, against the plant's cut-off
``WELD_ROWS_RCOND`` (below it a direction counts as dependent and gets no reaction):

    python scripts/weld_rows_conditioning.py docs/tuning/eval_exp3_box_realistic.yaml \\
        --out results/realistic/exp3_box
    python scripts/weld_rows_conditioning.py --summary results/realistic/exp3_box

Exit code: the sweep's (0 every cell ok), 2 for bad arguments, 1 (with a one-line message)
for a directory without logs.
"""

import argparse
import json
from pathlib import Path
import sys

import numpy as np

EXACT = 1e-13       # below: J's round-off, exactly dependent rows


def observe(log_dir):
    """Patch the plant's row solve and the sweep's cell runner to log each cell's solves."""
    from absmc_bringup import sweep_run
    from arm_sim import dual_arm_plant

    log = []
    solve = dual_arm_plant.DualArmPlant._constrain_rows
    run_cell = sweep_run.run_cell

    def observed_solve(acceleration, weld_rows, locked, locked_target, mobility):
        out = solve(acceleration, weld_rows, locked, locked_target, mobility)
        if weld_rows is not None:
            rows = np.vstack((weld_rows[0], np.eye(locked.size)[locked]))
            sigma = np.linalg.svd(rows @ mobility @ rows.T, compute_uv=False)
            log.append((float(locked.sum()), float(np.abs(out[1].wrench).max()),
                        sigma[-1] / sigma[0]))
        return out

    def observed_cell(payload):
        log.clear()
        result = run_cell(payload)
        log_dir.mkdir(parents=True, exist_ok=True)
        np.save(log_dir / f'{payload["digest"][:16]}.npy', np.array(log).reshape(-1, 3))
        return result

    dual_arm_plant.DualArmPlant._constrain_rows = staticmethod(observed_solve)
    sweep_run.run_cell = observed_cell


def bands(log, cutoff):
    """One cell's solves (array (n, 3): held, wrench, ratio) by band of the ratio."""
    ratio = log[:, 2]
    gap = (ratio >= EXACT) & (ratio < cutoff)
    kept = ratio[ratio >= cutoff]
    return {'solves': int(ratio.size), 'exact': int(np.sum(ratio < EXACT)),
            'cut_near': int(gap.sum()),
            'smallest_cut_near': float(ratio[gap].min()) if gap.any() else None,
            'smallest_kept': float(kept.min()) if kept.size else None,
            'largest_wrench': float(log[:, 1].max()) if log.size else None}


def summary(directory, cutoff):
    """Markdown lines: per cell with a log, its bands; then the totals."""
    directory = Path(directory)
    logs = sorted((directory / 'weld_rows').glob('*.npy'))
    if not logs:
        raise SystemExit(f'weld_rows_conditioning: {directory}: no weld_rows/*.npy logs; '
                         'expected a directory this script ran')
    lines = [f'{directory}: cut-off {cutoff:g}, exactly dependent below {EXACT:g}', '',
             '| cell | controller | seed | solves | exactly dependent | nearly dependent, '
             'cut (smallest) | smallest kept | largest weld wrench |',
             '|---|---|---|---|---|---|---|---|']
    total = {'solves': 0, 'exact': 0, 'cut_near': 0}
    kept = []
    for path in logs:
        cell = json.loads((directory / 'cells' / path.stem / 'cell.json').read_text())
        found = bands(np.load(path), cutoff)
        for key in total:
            total[key] += found[key]
        if found['smallest_kept'] is not None:
            kept.append(found['smallest_kept'])
        near = found['cut_near'] and f'{found["cut_near"]} ({found["smallest_cut_near"]:.2g})'
        lines.append(f'| {path.stem} | {cell["controller"]} | {cell["seed"]} | '
                     f'{found["solves"]} | {found["exact"]} | {near or 0} | '
                     f'{found["smallest_kept"] or 0:.2g} | {found["largest_wrench"] or 0:.1f} |')
    smallest = f'{min(kept):.2g}' if kept else 'none'
    lines += ['', f'{len(logs)} cells, {total["solves"]} solves: {total["exact"]} exactly '
              f'dependent, {total["cut_near"]} nearly dependent and cut, the smallest kept '
              f'{smallest}']
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('spec', nargs='?', help='sweep spec (YAML) of a dual-arm box scenario')
    parser.add_argument('--out', help="results directory (as the sweep's --out)")
    parser.add_argument('--summary', metavar='DIR', nargs='+',
                        help="only print the bands of these directories' logs")
    args = parser.parse_args(argv)
    from arm_sim.dual_arm_plant import WELD_ROWS_RCOND
    if args.summary:
        for directory in args.summary:
            print('\n'.join(summary(directory, WELD_ROWS_RCOND)))
        return 0
    if not args.spec or not args.out:
        parser.error('expected SPEC and --out, or --summary DIR')
    from absmc_bringup import sweep
    observe(Path(args.out) / 'weld_rows')
    code = sweep.main([args.spec, '--out', args.out, '--workers', '0'])
    if code == 0:
        print('\n'.join(summary(args.out, WELD_ROWS_RCOND)))
    return code


if __name__ == '__main__':
    sys.exit(main())
