"""What a wake-up costs on this machine: the constant that limits the graph's layouts.

Prints the CPU time (user + system, the whole process) per iteration of a 1 kHz sleep loop,
per cross-thread wake-up (threading.Event), and per message received over DDS from another
process (rclpy raw subscription on the EventsExecutor, Fast DDS shared memory, the graph's
QoS), each over 5000 iterations::

    source scripts/env.sh && python scripts/bench_wakeup.py
"""

import os
import resource
import subprocess
import sys
import threading
import time

COUNT = 5000
PERIOD = 0.001


def cpu_s():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def paced(action):
    """CPU s per iteration of action() at 1 kHz (absolute deadlines)."""
    start, deadline = cpu_s(), time.perf_counter()
    for _ in range(COUNT):
        action()
        deadline += PERIOD
        delay = deadline - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    return (cpu_s() - start) / COUNT


def thread_wake():
    event, stop, woken = threading.Event(), threading.Event(), [0]

    def waiter():
        while not stop.is_set():
            if event.wait(0.5):
                event.clear()
                woken[0] += 1
    thread = threading.Thread(target=waiter)
    thread.start()
    time.sleep(0.1)
    per_iteration = paced(event.set)
    stop.set()
    event.set()
    thread.join()
    return per_iteration, woken[0]


def publisher(count):
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.task import Future
    from std_msgs.msg import Float64MultiArray

    from absmc_ros.ros_messages import GRAPH_QOS
    rclpy.init()
    node = rclpy.create_node('bench_wakeup_publisher')
    executor = EventsExecutor()
    executor.add_node(node)
    publisher = node.create_publisher(Float64MultiArray, '/bench_wakeup', GRAPH_QOS)
    while publisher.get_subscription_count() < 1:
        executor.spin_until_future_complete(Future(), timeout_sec=0.05)
    time.sleep(0.5)
    data = bytes(200)
    deadline = time.perf_counter()
    for _ in range(count):
        publisher.publish(data)
        deadline += PERIOD
        delay = deadline - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
    time.sleep(0.5)
    node.destroy_node()
    rclpy.try_shutdown()


def dds_delivery():
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rclpy.task import Future
    from std_msgs.msg import Float64MultiArray

    from absmc_ros.ros_messages import GRAPH_QOS
    rclpy.init()
    node = rclpy.create_node('bench_wakeup_subscriber')
    executor = EventsExecutor()
    executor.add_node(node)
    warmup = 200
    received = {'count': 0, 'cpu': None}

    def on_message(_):
        received['count'] += 1
        if received['count'] == warmup:
            received['cpu'] = cpu_s()
    node.create_subscription(Float64MultiArray, '/bench_wakeup', on_message, GRAPH_QOS,
                             raw=True)
    child = subprocess.Popen([sys.executable, __file__, '--publisher', str(COUNT + warmup)])
    while child.poll() is None:
        executor.spin_until_future_complete(Future(), timeout_sec=0.1)
    end = cpu_s()
    node.destroy_node()
    rclpy.try_shutdown()
    messages = received['count'] - warmup
    if child.returncode or received['cpu'] is None or messages <= 0:
        raise SystemExit(f'bench_wakeup: the publisher failed (exit {child.returncode}, '
                         f'{received["count"]} messages)')
    return (end - received['cpu']) / messages, messages


def main():
    if sys.argv[1:2] == ['--publisher']:
        publisher(int(sys.argv[2]))
        return 0
    os.environ.setdefault('ROS_DOMAIN_ID', str(150 + os.getpid() % 50))
    sleep = paced(lambda: None)
    wake, woken = thread_wake()
    delivery, messages = dds_delivery()
    print(f'1 kHz sleep loop:          {sleep * 1e6:6.1f} us CPU per iteration')
    print(f'+ a cross-thread wake-up:  {(wake - sleep) * 1e6:6.1f} us CPU ({woken} wake-ups)')
    print(f'DDS delivery (subscriber): {delivery * 1e6:6.1f} us CPU per message ({messages})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
