"""The recorder's bag writing: rosbags' MCAP storage against the recorder's packed one.

Writes the same 40 000 messages (8 topics, 120 bytes each: a recorded paper_sim second is
8 000) with rosbags' Writer and with absmc_bringup.bag_writer's, and prints for each the
mean CPU per message and the longest single write (the one that closes a 1 MiB chunk and
writes its message indexes, during which a recorder in the loop's thread holds the loop)::

    source scripts/env.sh && python scripts/bench_bag_writer.py
"""

from pathlib import Path
import sys
import tempfile
import time

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

from absmc_bringup import bag_writer

MESSAGES = 40_000
TOPICS = 8
DATA = bytes(120)


def measure(writer_class, folder):
    writer = writer_class(folder / 'bag', version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    store = get_typestore(Stores.ROS2_JAZZY)
    connections = [writer.add_connection(f'/topic_{i}', 'std_msgs/msg/Float64MultiArray',
                                         typestore=store) for i in range(TOPICS)]
    longest = 0
    start = time.process_time()
    for k in range(MESSAGES):
        before = time.perf_counter_ns()
        writer.write(connections[k % TOPICS], k * 125_000, DATA)
        longest = max(longest, time.perf_counter_ns() - before)
    cpu = time.process_time() - start
    writer.close()
    return cpu / MESSAGES, longest


def main():
    print('| storage | CPU per message (us) | longest write (ms) |')
    print('|---|---|---|')
    with tempfile.TemporaryDirectory() as folder:
        for label, writer_class in (('rosbags McapWriter', Writer),
                                    ('recorder (packed)', bag_writer._PackedWriter)):
            run = Path(folder) / label.split()[0]
            run.mkdir()
            per_message, longest = measure(writer_class, run)
            print(f'| {label} | {per_message * 1e6:.1f} | {longest * 1e-6:.2f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
