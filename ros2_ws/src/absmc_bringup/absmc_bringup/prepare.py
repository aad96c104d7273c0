"""Validate a scenario and write the parameter file one graph run uses.

``scripts/run_experiment.sh`` calls it before starting any node, so a bad scenario is
refused with one line before anything runs, and the run directory keeps the exact,
complete parameters every node received (``params.yaml``). Besides the parameters it builds
every core (plant, observer, trajectory, controller) as the nodes will, without stepping, so
a bad disturbance term or a wrong array length is refused here with the node's reason, and
so is a run too long for bag_metrics to read back in the memory available::

    ros2 run absmc_bringup prepare --scenario paper_sim --controller pid_rc \\
        --mode lockstep --out results/run1

It prints ``key=value`` lines (duration, evaluation start, controller, realism profile and
seed) for the script. ``--realism PROFILE`` and ``--seed N`` set the scenario's realism
(absmc_experiment.realism); when the plant's sensors are not ideal, params.yaml also holds a
``recorder`` section whose ``topics`` add the ground-truth topics, so the recorder's start
gate waits for them and the bag holds the truth of every sample.
"""

import argparse
from pathlib import Path
import sys

from absmc_bringup.errors import BringupError
from absmc_bringup.offline import available_memory, trace_bytes, trace_shapes
from absmc_common import graph
from absmc_common.errors import AbsmcError
from absmc_controller.controllers import CONTROLLER_TYPES
from absmc_experiment.realism import add_realism_arguments
from absmc_experiment.scenario import close_cores, Scenario


# The recorder's topics for a plant whose sensors are not ideal: the truth is waited for.
TRUTH_TOPICS = [graph.TOPIC_TRUE_JOINT_STATES, graph.TOPIC_TRUE_MOTOR_STATES]


def prepare(scenario_name, out_dir, controller=None, mode=None, wait_for_subscribers=None,
            realism=None, seed=None):
    """Validate the scenario with overrides and write ``out_dir/params.yaml``.

    ``realism`` (profile) and ``seed`` replace the scenario's realism section's.

    Returns
    -------
    Scenario
        The validated scenario with the overrides applied.
    """
    overrides = {}
    if controller:
        overrides[graph.NODE_CONTROLLER] = {'controller_type': controller}
    if mode:
        overrides['/**'] = {'mode': mode}
    if wait_for_subscribers is not None:
        overrides[graph.NODE_ARM_SIM] = {'wait_for_subscribers': wait_for_subscribers}
    scenario = Scenario.load(scenario_name, realism, seed).with_overrides(overrides)
    cores = scenario.build_cores()
    try:
        shapes, cartesian = trace_shapes(cores, scenario.samples, len(scenario.joint_names))
        sensors_ideal = cores.plant.sensors_ideal
    finally:
        close_cores(cores)
    # The graph streams, but bag_metrics and report read the whole run back: a run they
    # cannot read is refused before it starts, not after hours.
    needed = trace_bytes({**shapes, **cartesian})
    available = available_memory()
    if available is not None and needed > available:
        raise BringupError(
            f'{scenario.path}: arm_sim: duration = {scenario.duration!r} s is '
            f'{scenario.samples} samples; reading the run back from its bag (bag_metrics, '
            f'report) needs about {needed} B ({needed / 2**30:.3g} GiB), {available} B '
            f'({available / 2**30:.3g} GiB) are available')
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # Imported here: the recorder node needs rclpy, the rest of prepare does not.
    extra = {}
    if not sensors_ideal:
        from absmc_bringup.recorder_node import DEFAULT_TOPICS
        extra[graph.NODE_RECORDER] = {'topics': DEFAULT_TOPICS + TRUTH_TOPICS}
    scenario.write_parameter_file(out / 'params.yaml', extra_sections=extra)
    return scenario


def main(argv=None):
    parser = argparse.ArgumentParser(prog='prepare', description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', required=True, help='built-in scenario name or a path')
    parser.add_argument('--controller', choices=CONTROLLER_TYPES)
    parser.add_argument('--mode', choices=('lockstep', 'realtime'))
    parser.add_argument('--wait-for-subscribers', type=int, default=None,
                        help='/joint_states subscribers arm_sim waits for before sample 0')
    add_realism_arguments(parser)
    parser.add_argument('--out', required=True, help='run directory')
    args = parser.parse_args(argv)
    try:
        scenario = prepare(args.scenario, args.out, args.controller, args.mode,
                           args.wait_for_subscribers, args.realism, args.seed)
    except AbsmcError as error:
        print(f'prepare: error: {error}', file=sys.stderr)
        return 2
    print(f'scenario={scenario.name}')
    print(f'controller={scenario.controller_type}')
    print(f'mode={scenario.nodes[graph.NODE_ARM_SIM]["mode"]}')
    print(f'duration={scenario.duration}')
    print(f'evaluation_start={scenario.experiment["evaluation_start"]}')
    print(f'realism={scenario.realism.profile}')
    print(f'seed={scenario.realism.seed}')
    print(f'params={Path(args.out) / "params.yaml"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
