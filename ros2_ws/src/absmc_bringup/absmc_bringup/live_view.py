"""What the Foxglove bridge needs that is not ROS (ROS-free): schemas and forwarding rates.

The bridge (:mod:`absmc_bringup.foxglove_bridge`) advertises each ROS topic as a Foxglove
channel with message encoding ``cdr`` and a ``ros2msg`` schema: the type's .msg text with
every type it uses appended, each after a line of 80 '=' and ``MSG: pkg/Name`` (the layout
of rosbag2's MCAP schemas, which the Foxglove app decodes).
"""

import math
from pathlib import Path

from rosbags.typesys import get_typestore, Stores

from absmc_bringup.errors import BringupError

SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'

_TYPESTORE = []


def ros2msg_schema(msgtype, typestore=None):
    """The ros2msg schema of ``msgtype`` ('pkg/msg/Name'): (schema name, UTF-8 bytes).

    Raises
    ------
    BringupError
        When the type store does not know the type.
    """
    if typestore is None:
        if not _TYPESTORE:
            _TYPESTORE.append(get_typestore(Stores.ROS2_JAZZY))
        typestore = _TYPESTORE[0]
    try:
        text, _ = typestore.generate_msgdef(msgtype, ros_version=2)
    except Exception:  # rosbags raises its own types for an unknown name
        raise BringupError(f'no message definition known for {msgtype!r}') from None
    return msgtype, text.encode()


def topic_rates(entries, default_hz):
    """Per-topic forwarding rates from ``['TOPIC=HZ', ...]`` entries.

    Parameters
    ----------
    entries : list of str
        Each 'TOPIC=HZ': the topic's messages are forwarded at most HZ times per second of
        wall time (HZ > 0).
    default_hz : float
        The rate of every other topic, Hz.

    Returns
    -------
    dict
        Topic -> rate in Hz (the default is not included).

    Raises
    ------
    BringupError
        For an entry that is not 'TOPIC=HZ' with a positive finite HZ.
    """
    rates = {}
    for entry in entries:
        topic, _, value = entry.rpartition('=')
        try:
            rate = float(value)
        except ValueError:
            rate = math.nan
        if not topic.startswith('/') or not math.isfinite(rate) or rate <= 0:
            raise BringupError(f'topic_rates: expected /TOPIC=HZ with HZ > 0, got {entry!r}')
        rates[topic] = rate
    if not (math.isfinite(default_hz) and default_hz > 0):
        raise BringupError(f'max_rate: expected a rate > 0 Hz, got {default_hz!r}')
    return rates


class Throttle:
    """When a topic is next due: at most ``rate_hz`` forwards per second (integer ns).

    A topic that fell behind (a slow poll) is due again one period after it was served,
    not in a burst.
    """

    __slots__ = ('period_ns', 'next_ns')

    def __init__(self, rate_hz):
        self.period_ns = max(1, round(1e9 / rate_hz))
        self.next_ns = 0

    def due(self, now_ns):
        """Whether the topic is due at ``now_ns``; if so, the next time is scheduled."""
        if now_ns < self.next_ns:
            return False
        # On time, or late by less than a period: the schedule keeps its phase (a timer's
        # jitter does not lower the rate); later than that, it starts again from now.
        late = now_ns - self.next_ns >= self.period_ns
        self.next_ns = (now_ns if late else self.next_ns) + self.period_ns
        return True


# --- the layout rendered from a bag (where no Foxglove app runs) -------------------------
def _message_path(path):
    """'/topic.a.b[0]' -> ('/topic', ['a', 'b', 0])."""
    topic, _, fields = path.partition('.')
    steps = []
    for part in fields.split('.'):
        name, _, index = part.partition('[')
        steps.append(name)
        if index:
            steps.append(int(index.rstrip(']')))
    return topic, steps


def _plot_panels(node):
    if node.get('type') == 'panel':
        return [node] if node.get('panelType') == 'Plot' else []
    return [panel for item in node.get('items', []) for panel in _plot_panels(item['content'])]


def render_layout(bag, layout_path, out_path):
    """Draw the layout's Plot panels from a recorded bag, one axes each (matplotlib).

    Series over time use the sample time (the bag's log time); a panel with ``xAxisVal``
    custom plots each series over its ``xValuePath``. Series whose topic the bag lacks are
    left out, and a panel without any says so.

    Parameters
    ----------
    bag : str or Path
        A rosbag2 bag of the graph (scripts/run_experiment.sh).
    layout_path : str or Path
        A Foxglove layout (docs/foxglove_layout.json).
    out_path : str or Path
        The PNG to write.
    """
    import json

    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from rosbags.highlevel import AnyReader

    panels = _plot_panels(json.loads(open(layout_path, encoding='utf-8').read())['content'])
    wanted = {}
    for panel in panels:
        for series in panel['config']['paths']:
            for key in ('value', 'xValuePath'):
                if key in series:
                    wanted[series[key]] = _message_path(series[key])
    values = {path: ([], []) for path in wanted}
    with AnyReader([Path(bag)]) as reader:
        topics = {topic for topic, _ in wanted.values()}
        connections = [c for c in reader.connections if c.topic in topics]
        for connection, log_ns, raw in reader.messages(connections=connections):
            message = reader.deserialize(raw, connection.msgtype)
            for path, (topic, steps) in wanted.items():
                if topic != connection.topic:
                    continue
                value = message
                for step in steps:
                    value = value[step] if isinstance(step, int) else getattr(value, step)
                values[path][0].append(log_ns * 1e-9)
                values[path][1].append(float(value))
    figure, axes = plt.subplots(2, (len(panels) + 1) // 2, figsize=(15, 7), squeeze=False)
    for panel, ax in zip(panels, axes.ravel()):
        custom = panel['config'].get('xAxisVal') == 'custom'
        drawn = 0
        for series in panel['config']['paths']:
            times, ys = values[series['value']]
            if not ys:
                continue
            if custom:
                xs = values[series['xValuePath']][1]
            else:
                # log times of unstamped arrays are the newest stamp received: in order
                order = sorted(range(len(times)), key=times.__getitem__)
                xs, ys = [times[i] for i in order], [ys[i] for i in order]
            ax.plot(xs, ys, label=series.get('label', series['value']), linewidth=1)
            drawn += 1
        ax.set_title(panel.get('title', ''), fontsize=9)
        ax.set_xlabel('x [m]' if custom else 't [s]')
        if drawn:
            ax.legend(fontsize=8)
        else:
            ax.text(0.5, 0.5, 'not in this bag', ha='center', va='center',
                    transform=ax.transAxes)
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    figure.tight_layout()
    figure.savefig(out_path, dpi=100)
    plt.close(figure)


def main(argv=None):
    """``python -m absmc_bringup.live_view BAG [--layout L] --out PNG``."""
    import argparse
    parser = argparse.ArgumentParser(
        prog='python -m absmc_bringup.live_view',
        description="Draw a Foxglove layout's plot panels from a recorded bag.")
    parser.add_argument('bag')
    parser.add_argument('--layout', default='docs/foxglove_layout.json')
    parser.add_argument('--out', required=True)
    args = parser.parse_args(argv)
    render_layout(args.bag, args.layout, args.out)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
