"""Headless pictures of a dual-arm run: the robot at a few instants, the end-effector paths.

:func:`render_run` writes, next to a run's ``metrics.json``:

- ``robot_snapshots.png``: the robot (and the carried box) at a few instants of the run,
  rendered by PyBullet's software TinyRenderer (``ER_TINY_RENDERER`` in a DIRECT client: no
  display, no GPU), from the recorded joint positions;
- ``ee_paths.png``: each hand's path in its arm's base frame (3-D) against its reference,
  and the end-effector position error |p - p_ref| over time (when the trace holds
  Cartesian references).

Usage::

    python -m absmc_analysis.render TRACE.npz --scenario NAME --out DIR
"""

import argparse
from pathlib import Path
import sys

from matplotlib.figure import Figure
import numpy as np

from absmc_analysis.errors import AnalysisError
from absmc_experiment.metrics import ARM_SIDES, ee_error, Trace

SNAPSHOTS = 4                       # instants of the robot picture
IMAGE_SIZE = (480, 400)             # width, height of each snapshot in pixels
# Camera: in front of the robot and to its right, above the hands (world frame, m, deg).
CAMERA = {'target': (0.15, 0.0, 0.25), 'distance': 1.3, 'yaw': 60.0, 'pitch': -20.0}


def snapshot_times(trace, count=SNAPSHOTS):
    """Sample indices of ``count`` instants that show the run's postures best.

    The first sample, then repeatedly the sample whose hand positions (joint positions
    without them) are farthest from those already chosen (farthest-point sampling over a
    10 ms grid), in time order: the extremes of the motion rather than equal phases of a
    periodic one.
    """
    samples = len(trace.time)
    period = float(np.median(np.diff(trace.time))) if samples > 1 else 1.0
    grid = np.arange(0, samples, max(1, int(round(0.01 / period))))
    if trace.ee_position is not None:
        points = np.asarray(trace.ee_position, float)[grid].reshape(len(grid), -1)
    else:
        points = np.asarray(trace.position, float)[grid]
    chosen = [0]
    distance = np.linalg.norm(points - points[0], axis=1)
    while len(chosen) < min(count, len(grid)):
        best = int(np.argmax(distance))
        if distance[best] <= 0.0:
            break
        chosen.append(best)
        distance = np.minimum(distance, np.linalg.norm(points - points[best], axis=1))
    return sorted(int(grid[k]) for k in chosen)


def render_snapshots(trace, scenario, indices):
    """Images (height, width, 3) of the robot at the given sample indices.

    The plant is rebuilt from the scenario (so a carried box is drawn too) and set to each
    recorded state; nothing is simulated.

    Raises
    ------
    AnalysisError
        When the scenario's plant cannot draw itself (not the dual arm).
    """
    import arm_sim.config              # imported here: only the pictures need PyBullet
    from absmc_common import graph
    plant = arm_sim.config.build_plant(scenario.nodes[graph.NODE_ARM_SIM],
                                       scenario.joint_names, scenario.period_ns)
    try:
        if not plant.can_render:
            raise AnalysisError(f'scenario {scenario.name!r}: its plant '
                                f'({type(plant).__name__}) cannot be drawn; render needs '
                                'plant_type dual_arm')
        images = []
        for k in indices:
            plant.state = np.vstack((trace.position[k], trace.velocity[k], trace.current[k]))
            images.append(plant.render_image(*IMAGE_SIZE, **CAMERA))
        return images
    finally:
        plant.close()


def _title(trace):
    return f'{trace.scenario} - {trace.controller}'


def plot_snapshots(trace, images, indices, path):
    """Write the snapshots side by side, each captioned with its time, to path (PNG)."""
    figure = Figure(figsize=(3.2 * len(images), 3.0), dpi=100)
    for column, (image, k) in enumerate(zip(images, indices)):
        axes = figure.add_subplot(1, len(images), column + 1)
        axes.imshow(image)
        axes.set_title(f't = {trace.time[k]:.2f} s', fontsize=10)
        axes.axis('off')
    figure.suptitle(_title(trace), fontsize=11)
    figure.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.86, wspace=0.03)
    figure.savefig(path)


def _equal_axes(axes, points, minimum=10.0):
    """Same scale on the three axes (a cube around the points, edge >= minimum mm)."""
    low, high = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (low + high)
    half = 0.55 * max(float(np.max(high - low)), minimum)
    for axis, c in zip('xyz', centre):
        getattr(axes, f'set_{axis}lim')(c - half, c + half)
        getattr(axes, f'{axis}axis').get_major_formatter().set_useOffset(False)
    axes.set_box_aspect((1.0, 1.0, 1.0))


def plot_paths(trace, path, window_start=0.0):
    """Write the hand paths (3-D, base frames) and the position error over time (PNG)."""
    if trace.ee_position is None:
        raise AnalysisError('the trace holds no end-effector positions (not a dual-arm run)')
    has_reference = trace.ee_reference is not None
    columns = len(ARM_SIDES) + (1 if has_reference else 0)
    figure = Figure(figsize=(4.6 * columns, 4.4), dpi=100)
    for column, side in enumerate(ARM_SIDES):
        axes = figure.add_subplot(1, columns, column + 1, projection='3d')
        actual = 1e3 * trace.ee_position[:, column]
        axes.plot(actual[:, 0], actual[:, 1], actual[:, 2], color='tab:blue', linewidth=1.5,
                  label='hand')
        if has_reference:
            reference = 1e3 * trace.ee_reference[:, column]
            axes.plot(reference[:, 0], reference[:, 1], reference[:, 2], color='tab:orange',
                      linewidth=1.0, linestyle='--', label='reference')
        axes.scatter(*actual[0], color='k', s=12, label='start')
        _equal_axes(axes, actual)
        axes.set_xlabel('x mm', fontsize=8)
        axes.set_ylabel('y mm', fontsize=8)
        axes.set_zlabel('z mm', fontsize=8)
        axes.tick_params(labelsize=7)
        axes.set_title(f'{side} hand in {side}_base', fontsize=10)
        axes.legend(fontsize=7, loc='upper left')
    if has_reference:
        axes = figure.add_subplot(1, columns, columns)
        error = ee_error(trace)
        for column, side in enumerate(ARM_SIDES):
            axes.plot(trace.time, 1e3 * error[:, column], linewidth=1.0, label=side)
        axes.axvline(window_start, color='grey', linewidth=0.8, linestyle=':')
        axes.set_yscale('log')
        # from a fifth of the smallest error in the evaluation window (the exact start of a
        # run, with zero error, would stretch the log scale)
        inside = error[trace.time >= window_start]
        if inside.size and np.max(inside) > 0.0:
            axes.set_ylim(bottom=max(0.2e3 * float(np.min(inside[inside > 0.0])), 1e-7))
        axes.set_xlabel('t s', fontsize=9)
        axes.set_ylabel('|p - p_ref| mm', fontsize=9)
        axes.set_title('end-effector position error', fontsize=10)
        axes.grid(True, which='both', linewidth=0.3)
        axes.legend(fontsize=8)
        axes.tick_params(labelsize=8)
    figure.suptitle(_title(trace), fontsize=11)
    figure.subplots_adjust(left=0.02, right=0.98, bottom=0.12, top=0.86, wspace=0.25)
    figure.savefig(path)


def render_run(trace, scenario, out_dir):
    """Write ``robot_snapshots.png`` and ``ee_paths.png`` of a dual-arm run into out_dir.

    ``ee_paths.png`` only when the trace holds end-effector positions (offline runs do).

    Parameters
    ----------
    trace : Trace
        The run (offline or from a bag), with ee_position for the paths.
    scenario : absmc_experiment.scenario.Scenario
        Its scenario: the plant (with the box, when there is one) is rebuilt from it.
    out_dir : str or Path
        Directory (created when missing), normally the one holding metrics.json.

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    indices = snapshot_times(trace)
    images = render_snapshots(trace, scenario, indices)
    written = [out / 'robot_snapshots.png']
    plot_snapshots(trace, images, indices, written[0])
    if trace.ee_position is not None:
        written.append(out / 'ee_paths.png')
        plot_paths(trace, written[1], scenario.experiment['evaluation_start'])
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='render', description='Pictures of a dual-arm run: robot snapshots (PyBullet '
        'TinyRenderer, headless) and the end-effector paths.')
    parser.add_argument('trace', help='trace.npz of the run')
    parser.add_argument('--scenario', required=True,
                        help="the run's scenario: built-in name or path")
    parser.add_argument('--out', required=True, help='directory for the PNG files')
    args = parser.parse_args(argv)
    from absmc_common.errors import AbsmcError
    from absmc_experiment.scenario import Scenario
    try:
        trace = Trace.load(args.trace)
        written = render_run(trace, Scenario.load(args.scenario), args.out)
    except AbsmcError as error:
        print(f'render: error: {error}', file=sys.stderr)
        return 2
    for path in written:
        print(f'render: wrote {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
