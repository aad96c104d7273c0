"""Two hosts on one machine: Linux network namespaces joined by a veth pair.

Each host is a network namespace of its own (own loopback, own interface, own address on a
/24 of 10.231.0.0/16), so DDS traffic between them crosses a real network stack (UDP over
the veth link), never shared memory or loopback. Names are unique per test process and
call; ``close()`` (also on failure, as a context manager) kills every process still inside
a namespace and deletes the namespaces, which removes the veth pair with them.

Needs root (CAP_SYS_ADMIN) and iproute2's ``ip``; ``unavailable()`` says why not, for a
pytest skip.
"""

import itertools
import os
import shutil
import signal
import subprocess
import sys
import time

_COUNTER = itertools.count()


def _ip(*arguments, check=True):
    return subprocess.run(['ip', *arguments], capture_output=True, text=True, check=check)


def unavailable():
    """Why network namespaces cannot be made here (a one-line reason), or None if they can."""
    if shutil.which('ip') is None:
        return 'no iproute2 `ip` command on PATH'
    probe = f'absmc-probe-{os.getpid()}-{next(_COUNTER)}'
    result = _ip('netns', 'add', probe, check=False)
    if result.returncode != 0:
        return f'cannot create a network namespace: {result.stderr.strip()}'
    _ip('netns', 'del', probe, check=False)
    return None


class TwoHosts:
    """Two network namespaces ``plant`` and ``control`` joined by one veth pair.

    Parameters
    ----------
    roles : tuple of str
        The two hosts' roles, e.g. ('plant', 'control'); ``namespace[role]`` is the
        namespace's name and ``address[role]`` its IPv4 address.
    """

    def __init__(self, roles=('plant', 'control')):
        if len(roles) != 2:
            raise ValueError(f'TwoHosts needs 2 roles, got {roles!r}')
        self.roles = tuple(roles)
        serial = next(_COUNTER)
        tag = f'{os.getpid()}-{serial}'
        # A /24 per instance: concurrent test processes never share an address.
        subnet = (os.getpid() * 8 + serial) % 250 + 1
        self.namespace = {role: f'absmc-{tag}-{role}' for role in self.roles}
        self.address = {role: f'10.231.{subnet}.{i + 1}' for i, role in enumerate(self.roles)}
        # Interface names: at most 15 characters.
        short = f'{os.getpid() % 100000}{serial % 100}'
        self.interface = {role: f'ab{short}{"ab"[i]}' for i, role in enumerate(self.roles)}
        self._created = []
        try:
            self._create()
        except BaseException:
            self.close()
            raise

    def _create(self):
        for role in self.roles:
            _ip('netns', 'add', self.namespace[role])
            self._created.append(self.namespace[role])
            _ip('-n', self.namespace[role], 'link', 'set', 'lo', 'up')
        a, b = self.roles
        # The pair is made in the first namespace and one end moved: never in the root one.
        _ip('-n', self.namespace[a], 'link', 'add', self.interface[a], 'type', 'veth',
            'peer', 'name', self.interface[b], 'netns', self.namespace[b])
        for role in self.roles:
            ns, interface = self.namespace[role], self.interface[role]
            _ip('-n', ns, 'addr', 'add', f'{self.address[role]}/24', 'dev', interface)
            _ip('-n', ns, 'link', 'set', interface, 'up')
            # A route for DDS discovery's multicast (239.255.0.1), as a LAN's default gives.
            _ip('-n', ns, 'route', 'add', '224.0.0.0/4', 'dev', interface)

    def command(self, role, argv):
        """``argv`` prefixed to run inside host ``role``'s namespace."""
        return ['ip', 'netns', 'exec', self.namespace[role], *argv]

    def run(self, role, argv, **kwargs):
        """subprocess.run of ``argv`` inside host ``role``."""
        return subprocess.run(self.command(role, argv), **kwargs)

    def popen(self, role, argv, **kwargs):
        """subprocess.Popen of ``argv`` inside host ``role``."""
        return subprocess.Popen(self.command(role, argv), **kwargs)

    def pids(self, role):
        """The PIDs of the processes inside host ``role``'s namespace."""
        result = _ip('netns', 'pids', self.namespace[role], check=False)
        return [int(pid) for pid in result.stdout.split()]

    def kill_all(self, role, sig=signal.SIGKILL, timeout=10.0):
        """Send ``sig`` to every process of host ``role``; True once none is left."""
        deadline = time.monotonic() + timeout
        while True:
            pids = self.pids(role)
            for pid in pids:
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            if not pids:
                return True
            if time.monotonic() > deadline:
                return False
            time.sleep(0.05)

    def set_link(self, up):
        """Bring the veth link up or down (one end down takes the carrier of both)."""
        role = self.roles[0]
        _ip('-n', self.namespace[role], 'link', 'set', self.interface[role],
            'up' if up else 'down')

    def link_is_up(self):
        """Whether the link carries traffic (both ends report LOWER_UP)."""
        for role in self.roles:
            state = _ip('-n', self.namespace[role], '-br', 'link', 'show',
                        self.interface[role]).stdout
            if 'LOWER_UP' not in state:
                return False
        return True

    def bytes_received(self, role):
        """Bytes host ``role``'s veth interface has received so far."""
        import json
        result = _ip('-n', self.namespace[role], '-s', '-j', 'link', 'show',
                     self.interface[role])
        return int(json.loads(result.stdout)[0]['stats64']['rx']['bytes'])

    def clock_probe(self, role, samples, environment, timeout=120.0):
        """Start, inside host ``role``, a probe that prints 'reached' (and exits 0) once the
        graph's /clock reaches sample ``samples`` (exit 1 after ``timeout`` s); returned
        once it is subscribed.

        Started before the graph, so that it sees the samples as they come (a probe started
        late would get the transient-local history of a run already over). A condition, not
        a delay: five processes on two hosts can take seconds to match.
        """
        probe = self.popen(role, [sys.executable, __file__, 'clock', str(samples),
                                  str(timeout)],
                           env=environment, stdout=subprocess.PIPE, text=True)
        line = probe.stdout.readline()
        if line.strip() != 'subscribed':
            probe.kill()
            probe.wait()
            raise RuntimeError(f'the /clock probe did not start: {line!r}')
        return probe

    def close(self):
        """Kill what still runs inside and delete the namespaces (and so the veth pair)."""
        errors = []
        for ns in reversed(self._created):
            role = next(r for r in self.roles if self.namespace[r] == ns)
            if not self.kill_all(role):
                errors.append(f'processes left in {ns}: {self.pids(role)}')
            result = _ip('netns', 'del', ns, check=False)
            if result.returncode != 0:
                errors.append(f'ip netns del {ns}: {result.stderr.strip()}')
        self._created = []
        if errors:
            raise RuntimeError('; '.join(errors))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def leftovers():
    """Namespaces and links this process made that still exist (names), for a clean check.

    Links are looked for in the root namespace (where one would be if a namespace's
    deletion had failed to take it along); other processes' namespaces are not counted.
    """
    own = f'absmc-{os.getpid()}-'
    namespaces = [line.split()[0] for line in _ip('netns', 'list').stdout.splitlines()
                  if line.startswith(own)]
    prefix = f'ab{os.getpid() % 100000}'
    links = [line.split()[0].split('@')[0] for line in _ip('-br', 'link').stdout.splitlines()
             if line.startswith(prefix)]
    return namespaces + links


def _wait_for_clock(samples, timeout):
    """Exit 0 once /clock reaches sample ``samples`` (1 ms samples), 1 after ``timeout`` s."""
    import rclpy
    from rclpy.experimental import EventsExecutor
    from rosgraph_msgs.msg import Clock

    from absmc_ros.ros_messages import GRAPH_QOS, stamp_to_ns

    rclpy.init()
    node = rclpy.create_node('netns_clock_probe')
    latest = [-1]

    def on_clock(message):
        latest[0] = max(latest[0], stamp_to_ns(message.clock))
    node.create_subscription(Clock, '/clock', on_clock, GRAPH_QOS)
    print('subscribed', flush=True)
    executor = EventsExecutor()
    executor.add_node(node)
    deadline = time.monotonic() + timeout
    while latest[0] < samples * 1_000_000 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    if latest[0] >= samples * 1_000_000:
        # Said at once: tearing rclpy down can take seconds on a loaded machine.
        print('reached', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if latest[0] >= samples * 1_000_000 else 1


if __name__ == '__main__':
    if len(sys.argv) != 4 or sys.argv[1] != 'clock':
        sys.exit('usage: netns_hosts.py clock SAMPLES TIMEOUT_S')
    sys.exit(_wait_for_clock(int(sys.argv[2]), float(sys.argv[3])))
