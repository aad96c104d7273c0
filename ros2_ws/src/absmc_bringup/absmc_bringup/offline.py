"""The offline runner: the graph's cores composed in one process, without ROS.

Step order per sample k (``docs/graph.md``):

1. the plant gives x_k at t_k = k*Ts, and its sensors' measurement y_k of it;
2. the observer updates from y_k and u_{k-1} (the command applied over the last sample);
3. the trajectory gives the reference for t_k;
4. the controller computes u_k from y_k, the reference and D_hat_k;
5. the plant applies u_k over [t_k, t_k+1].

The trace keeps the true state x_k (the metrics evaluate it) and, when the sensors are not
ideal, the measurement beside it (``measured_*``) and the voltage the drive applied
(``applied_voltage``). With ideal sensors y_k is x_k bit for bit.

With the dual-arm plant the trace also records, at sample k (before step 5, so nothing
changes the run), each end effector's position in its arm's base frame, the wrist
wrenches in the world frame and, when a box is carried, its pose and weld; with a Cartesian
trajectory (one that has ``cartesian_sample(t)``) the end-effector references.

Usage::

    ros2 run absmc_bringup offline paper_sim [--controller pid_rc] [--realism realistic]
        [--seed N] --out DIR
"""

import argparse
import math
import os
from pathlib import Path
import sys

import numpy as np

from absmc_bringup.errors import BringupError
from absmc_common import graph
from absmc_common.cli import interrupted
from absmc_common.errors import AbsmcError
from absmc_common.timing import ns_to_s
from absmc_controller.controllers import CONTROLLER_TYPES
from absmc_experiment import document as metrics_json
from absmc_experiment.document import invalid_run_code, plant_status_warnings, write_document
from absmc_experiment.metrics import ARM_SIDES, format_summary, Trace
from absmc_experiment.realism import add_realism_arguments
from absmc_experiment.scenario import close_cores, Scenario


def run(scenario, controller_type=None):
    """Run a scenario to its duration and return its Trace.

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    controller_type : str, optional
        Overrides the scenario's controller.

    Raises
    ------
    absmc_experiment.errors.ExperimentError
        When a core refuses its parameters (naming the node).
    BringupError
        When the trace would not fit in the memory available (before anything is
        allocated), or when the controller produces a non-finite command (it is never
        applied).
    """
    names = scenario.joint_names
    n = len(names)
    steps = scenario.samples
    if steps < 2:
        raise BringupError(f'duration {scenario.duration!r} s is shorter than two samples')
    cores = scenario.build_cores(controller_type)
    plant, observer, trajectory, controller = cores
    labels = list(controller.DIAGNOSTIC_LABELS)
    shapes, cartesian = trace_shapes(cores, steps, n)
    try:
        arrays = _allocate(scenario, steps, {**shapes, **cartesian})
    except BringupError:
        close_cores(cores)
        raise
    time, state, reference, command, truth, estimate, diagnostics = (
        arrays[key] for key in _JOINT_FIELDS)
    measured, applied_voltage = arrays.get('measured'), arrays.get('applied_voltage')
    recorder = _CartesianRecorder(plant, trajectory, {key: arrays[key] for key in cartesian})

    q, dq, i = plant.measured_state
    observer.reset(q, dq, i)
    applied = np.zeros(n)
    for k in range(steps):
        sensed = plant.measured_state
        q, dq, i = sensed
        t = ns_to_s(plant.time_ns)
        d_hat = observer.estimate(dq, i) if k == 0 else observer.update(q, dq, i, applied)
        ref = trajectory.sample(t)
        u = controller.step(q, dq, i, ref, d_hat)
        if not np.all(np.isfinite(u)):
            raise BringupError(f'controller produced a non-finite command {u!r} at t = {t} s')
        time[k] = t
        state[k] = plant.state
        if measured is not None:
            measured[k] = sensed
        reference[k] = ref
        command[k] = u
        truth[k] = plant.true_disturbance()
        estimate[k] = d_hat
        diagnostics[k] = controller.diagnostics
        recorder.record(k, t)
        applied = plant.step(u)     # after the drive's command limit, as arm_sim applies it
        if applied_voltage is not None:
            applied_voltage[k] = applied
    trace = Trace(time=time, joint_names=list(names), position=state[:, 0],
                  velocity=state[:, 1], current=state[:, 2], reference=reference,
                  command=command, true_disturbance=truth,
                  estimated_disturbance=estimate if controller.uses_observer else None,
                  diagnostics=diagnostics, diagnostic_labels=labels, scenario=scenario.name,
                  controller=controller_type or scenario.controller_type,
                  **recorder.arrays())
    if measured is not None:
        trace.measured_position, trace.measured_velocity, trace.measured_current = (
            measured[:, 0], measured[:, 1], measured[:, 2])
        applied_voltage[-1] = np.nan    # as in the graph, where the run ends before it
        trace.applied_voltage = applied_voltage
    # The plant's counters, as arm_sim publishes them (no strays or watchdog offline).
    trace.plant_status = offline_plant_status(plant)
    return trace


def offline_plant_status(plant):
    """The plant status of a finished offline run, keyed by graph.PLANT_STATUS_LABELS."""
    drive = plant.drive
    status = dict.fromkeys(graph.PLANT_STATUS_LABELS, 0.0)
    status.update(samples=float(plant.step_index), complete=1.0,
                  limited_commands=float(drive.limited_commands if drive else 0),
                  out_of_range_samples=float(drive.out_of_range_samples if drive else 0))
    return status


def available_memory():
    """Memory the kernel can give without swapping, in bytes, or None when unknown.

    ``MemAvailable`` of /proc/meminfo (Linux), else the free physical pages.
    """
    try:
        with open('/proc/meminfo', encoding='ascii') as stream:
            for line in stream:
                if line.startswith('MemAvailable:'):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf('SC_AVPHYS_PAGES') * os.sysconf('SC_PAGE_SIZE')
    except (OSError, ValueError, AttributeError):
        return None


# The joint arrays every run has, in run()'s order.
_JOINT_FIELDS = ('time', 'state', 'reference', 'command', 'truth', 'estimate', 'diagnostics')


def trace_shapes(cores, steps, joint_count):
    """Shapes of a run's trace arrays: (joint arrays, Cartesian arrays), field -> shape.

    The joint arrays include ``measured`` (K, 3, n) and ``applied_voltage`` (K, n) when the
    plant's sensors are not ideal.
    """
    labels = cores.controller.DIAGNOSTIC_LABELS
    n = joint_count
    shapes = {'time': (steps,), 'state': (steps, 3, n), 'reference': (steps, 4, n),
              'command': (steps, n), 'truth': (steps, 2, n), 'estimate': (steps, 2, n),
              'diagnostics': (steps, len(labels), n)}
    if not cores.plant.sensors_ideal:
        shapes['measured'] = (steps, 3, n)
        shapes['applied_voltage'] = (steps, n)
    return shapes, _CartesianRecorder.shapes(cores.plant, cores.trajectory, steps)


def trace_bytes(shapes):
    """Bytes of float64 arrays of these shapes."""
    return 8 * sum(math.prod(shape) for shape in shapes.values())


def _allocate(scenario, steps, shapes):
    """Allocate the trace's float64 arrays, or refuse on one line if they cannot fit."""
    needed = trace_bytes(shapes)
    available = available_memory()

    def refusal(detail):
        return BringupError(
            f'{scenario.path}: arm_sim: duration = {scenario.duration!r} s is {steps} samples; '
            f'the offline trace needs {needed} B ({needed / 2**30:.3g} GiB), {detail}')

    if available is not None and needed > available:
        raise refusal(f'{available} B ({available / 2**30:.3g} GiB) are available')
    try:
        return {key: np.empty(shape) for key, shape in shapes.items()}
    except MemoryError:
        raise refusal('more than this process can allocate') from None


class _CartesianRecorder:
    """End-effector, wrist and box data of a run, recorded when plant and trajectory have them.

    Parameters
    ----------
    plant : object
        The plant; recorded: ``end_effector_poses()`` (positions in the base frames),
        ``wrist_wrenches('world')`` and, when ``plant.box`` is set, ``box_pose()`` and
        ``box_closure()``.
    trajectory : object
        Recorded: ``cartesian_sample(t)``, (2, 3) m, when the trajectory has it.
    data : dict
        Trace field -> array to fill, shaped as :meth:`shapes` says.
    """

    def __init__(self, plant, trajectory, data):
        self.plant = plant
        self.trajectory = trajectory
        self.data = data

    @staticmethod
    def shapes(plant, trajectory, steps):
        """Trace field -> array shape for the data this plant and trajectory have."""
        shapes = {}
        if plant.has_end_effectors:
            shapes['ee_position'] = (steps, len(ARM_SIDES), 3)
        if plant.has_end_effectors:
            shapes['wrist_wrench'] = (steps, len(ARM_SIDES), 6)
        if plant.box is not None:
            shapes['box_pose'] = (steps, 7)
            shapes['box_closure_wrench'] = (steps, 6)
            shapes['box_closure_error'] = (steps, 2)
        if trajectory.is_cartesian:
            shapes['ee_reference'] = (steps, len(ARM_SIDES), 3)
        return shapes

    def record(self, k, t):
        """Record sample k at time t (s), before the plant steps."""
        data = self.data
        if 'ee_position' in data:
            poses = self.plant.end_effector_poses()
            for row, side in enumerate(ARM_SIDES):
                data['ee_position'][k, row] = poses[side]['base'].position
        if 'wrist_wrench' in data:
            wrenches = self.plant.wrist_wrenches('world')
            for row, side in enumerate(ARM_SIDES):
                data['wrist_wrench'][k, row, :3] = wrenches[side].force
                data['wrist_wrench'][k, row, 3:] = wrenches[side].torque
        if 'box_pose' in data:
            pose = self.plant.box_pose()
            data['box_pose'][k, :3] = pose.position
            data['box_pose'][k, 3:] = pose.orientation
            wrench, position_error, angle_error = self.plant.box_closure()
            data['box_closure_wrench'][k] = wrench
            data['box_closure_error'][k] = (position_error, angle_error)
        if 'ee_reference' in data:
            data['ee_reference'][k] = self.trajectory.cartesian_sample(t)

    def arrays(self):
        """The recorded arrays, keyed by Trace field."""
        return dict(self.data)


def metrics_document(trace, scenario, source):
    """The metrics.json document of a run of ``scenario`` (schema in docs/analysis.md).

    Built by absmc_experiment.document.metrics_document, as bag_metrics and report build
    theirs. Dual-arm runs add ``per_arm`` (end-effector metrics, with ``per_arm_units``)
    and, with a carried box, ``box`` (with ``box_units``); see docs/experiments.md. A
    realistic run says how its plant differs from the nominal one (``realism``).
    """
    return metrics_json.metrics_document(
        trace, scenario.experiment['evaluation_start'], scenario.sample_period,
        scenario.name, source, scenario.experiment, trace.plant_status,
        None if scenario.realism.ideal else scenario.realism.document())


def write_results(trace, scenario, out_dir, source='offline'):
    """Write ``metrics.json`` and ``trace.npz`` into out_dir; return the metrics document."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    document = metrics_document(trace, scenario, source)
    trace.save(out / 'trace.npz')
    write_document(document, out / 'metrics.json')
    return document


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog='offline', description='Run a scenario with the cores in one process, no ROS.')
    parser.add_argument('scenario_name', nargs='?', metavar='SCENARIO',
                        help='built-in scenario name or a path (or --scenario)')
    parser.add_argument('--scenario', help='built-in scenario name or a path')
    parser.add_argument('--controller', choices=CONTROLLER_TYPES,
                        help="override the scenario's controller")
    add_realism_arguments(parser)
    parser.add_argument('--out', required=True, help='directory for metrics.json, trace.npz')
    args = parser.parse_args(argv)
    if (args.scenario is None) == (args.scenario_name is None):
        parser.error('expected one scenario: SCENARIO or --scenario')
    try:
        scenario = Scenario.load(args.scenario or args.scenario_name, args.realism, args.seed)
        trace = run(scenario, args.controller)
        document = write_results(trace, scenario, args.out)
    except AbsmcError as error:
        print(f'offline: error: {error}', file=sys.stderr)
        return 2
    except OSError as error:
        print(f'offline: error: cannot write into {args.out!r}: {error.strerror}',
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return interrupted('offline')
    for text in plant_status_warnings(document):
        print(f'offline: warning: {text}', file=sys.stderr)
    print(format_summary(document))
    print(f'offline: wrote {Path(args.out) / "metrics.json"} and {Path(args.out) / "trace.npz"}')
    return invalid_run_code(document, 'offline')


if __name__ == '__main__':
    sys.exit(main())
