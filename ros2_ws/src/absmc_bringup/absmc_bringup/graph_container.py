"""Several of the graph's nodes in one process, on one EventsExecutor (a component container).

Each node keeps its name, parameters and topics, so the graph is the same; what changes is
the process layout: messages between co-located nodes still go through DDS, but Fast DDS
hands them over in the publishing thread (intra-process), so no process has to be woken up
and scheduled per message, which is what limits five Python processes at 1 kHz on two cores
(see docs/benchmarks.md), and the nodes on sim time share one /clock subscription
(absmc_ros.sim_time). The recorder can join them (``recorder`` in ``--nodes``), as
rosbag2's recorder component does, and then records without any inter-process traffic::

    ros2 run absmc_bringup graph_container --nodes recorder,ndo_observer,trajectory_gen,\\
        absmc_controller,arm_sim --ros-args --params-file params.yaml \\
        --params-file recorder.yaml

The process ends when arm_sim (if it is in the container) finishes its run, or on SIGINT;
a recorder in it closes its bag either way (after SIGINT the other nodes stop at once and
the recorder alone drains what is queued for it, as absmc_ros.ros_node.run_nodes does for
any node that drains), and a failed write makes the exit code 1.

The Foxglove bridge (``foxglove_bridge``, docs/live_view.md) can join too, as foxglove_bridge
is composed in ROS 2: its readers then share the process's DDS participant, so a publisher
sends each message once to this process whatever the number of its readers here, and no
extra process is woken per message (scripts/bench_live_view.py measures the difference).
With the recorder in the same container the bridge needs no readers for the recorded
topics: it takes their messages from the recorder's callbacks (RecorderNode.tap).
"""

import argparse
import sys

from rclpy.utilities import remove_ros_args

from absmc_common import graph
from absmc_ros.ros_node import run_nodes


def _node_classes():
    # Imported on demand: each import pulls in that node's package.
    from absmc_bringup.foxglove_bridge import FoxgloveBridgeNode
    from absmc_bringup.recorder_node import RecorderNode
    from absmc_controller.controller_node import ControllerNode
    from arm_sim.arm_sim_node import ArmSimNode
    from ndo_observer.ndo_node import NdoNode
    from trajectory_gen.trajectory_node import TrajectoryNode
    return {graph.NODE_RECORDER: RecorderNode, BRIDGE: FoxgloveBridgeNode,
            graph.NODE_OBSERVER: NdoNode,
            graph.NODE_TRAJECTORY: TrajectoryNode, graph.NODE_CONTROLLER: ControllerNode,
            graph.NODE_ARM_SIM: ArmSimNode}


BRIDGE = 'foxglove_bridge'  # absmc_bringup.foxglove_bridge.NODE_NAME, without importing the SDK
# In creation order: the recorder and the bridge first, the plant last (it starts the run
# once the others are there).
NODE_NAMES = (graph.NODE_RECORDER, BRIDGE, graph.NODE_OBSERVER, graph.NODE_TRAJECTORY,
              graph.NODE_CONTROLLER, graph.NODE_ARM_SIM)
LOOP_NODE_NAMES = NODE_NAMES[2:]


def main(argv=None):
    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(prog='graph_container', description=__doc__.splitlines()[0])
    parser.add_argument('--nodes', default=','.join(LOOP_NODE_NAMES),
                        help='comma-separated node names, from: ' + ', '.join(NODE_NAMES)
                        + ' (default: all but the recorder and the bridge)')
    args = parser.parse_args(remove_ros_args(argv)[1:])
    names = [name.strip() for name in args.nodes.split(',') if name.strip()]
    unknown = [name for name in names if name not in NODE_NAMES]
    if unknown or not names:
        parser.error(f'unknown node {unknown[0] if unknown else "(none)"!r}; expected names '
                     'from: ' + ', '.join(NODE_NAMES))
    classes = _node_classes()
    factories = [classes[name] for name in sorted(names, key=NODE_NAMES.index)]
    if graph.NODE_RECORDER in names and BRIDGE in names:
        factories = _bridge_on_recorder(factories, classes)
    return run_nodes(factories, argv, 'graph_container')


def _bridge_on_recorder(factories, classes):
    """The factories with the bridge given the recorder (created before it: NODE_NAMES)."""
    made = {}

    def recorder():
        made['recorder'] = classes[graph.NODE_RECORDER]()
        return made['recorder']

    def bridge():
        return classes[BRIDGE](recorder=made['recorder'])
    swap = {classes[graph.NODE_RECORDER]: recorder, classes[BRIDGE]: bridge}
    return [swap.get(factory, factory) for factory in factories]


if __name__ == '__main__':
    sys.exit(main())
