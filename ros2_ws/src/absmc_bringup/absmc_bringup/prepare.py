"""Validate a scenario and write the parameter file one graph run uses.

``scripts/run_experiment.sh`` calls it before starting any node, so a bad scenario is
refused with one line before anything runs, and the run directory keeps the exact,
complete parameters every node received (``params.yaml``). Besides the parameters it builds
every core (plant, observer, trajectory, controller) as the nodes will, without stepping, so
a bad disturbance term or a wrong array length is refused here with the node's reason, and
so is a run too long for bag_metrics to read back in the memory available::

    ros2 run absmc_bringup prepare --scenario paper_sim --controller pid_rc \\
        --mode lockstep --out results/run1

It prints ``key=value`` lines (duration, evaluation start, controller) for the script.
"""

import argparse
from pathlib import Path
import sys

from absmc_bringup.errors import BringupError
from absmc_bringup.offline import available_memory, trace_bytes, trace_shapes
from absmc_bringup.scenario import close_cores, Scenario
from absmc_common import graph
from absmc_common.errors import AbsmcError
from absmc_controller.controllers import CONTROLLER_TYPES


def prepare(scenario_name, out_dir, controller=None, mode=None, wait_for_subscribers=None):
    """Validate the scenario with overrides and write ``out_dir/params.yaml``.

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
    scenario = Scenario.load(scenario_name).with_overrides(overrides)
    cores = scenario.build_cores()
    try:
        shapes, cartesian = trace_shapes(cores, scenario.samples, len(scenario.joint_names))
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
    scenario.write_parameter_file(out / 'params.yaml')
    return scenario


def main(argv=None):
    parser = argparse.ArgumentParser(prog='prepare', description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', required=True, help='built-in scenario name or a path')
    parser.add_argument('--controller', choices=CONTROLLER_TYPES)
    parser.add_argument('--mode', choices=('lockstep', 'realtime'))
    parser.add_argument('--wait-for-subscribers', type=int, default=None,
                        help='/joint_states subscribers arm_sim waits for before sample 0')
    parser.add_argument('--out', required=True, help='run directory')
    args = parser.parse_args(argv)
    try:
        scenario = prepare(args.scenario, args.out, args.controller, args.mode,
                           args.wait_for_subscribers)
    except AbsmcError as error:
        print(f'prepare: error: {error}', file=sys.stderr)
        return 2
    print(f'scenario={scenario.name}')
    print(f'controller={scenario.controller_type}')
    print(f'mode={scenario.nodes[graph.NODE_ARM_SIM]["mode"]}')
    print(f'duration={scenario.duration}')
    print(f'evaluation_start={scenario.experiment["evaluation_start"]}')
    print(f'params={Path(args.out) / "params.yaml"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
