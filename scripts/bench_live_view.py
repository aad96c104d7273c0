"""The cost of the live view: the graph without and with ``--live`` and a subscribed client.

Alternates pairs of runs of one scenario (shortened) in one configuration (``--mode``,
``--layout``, recording on unless ``--no-record``): one without the Foxglove bridge, one
with ``--live`` and a WebSocket client subscribed to every channel the bridge advertises
(the order swaps every pair, so a drift of the machine's load hits both kinds alike). The
figure of a run is, in lockstep, its real-time factor (arm_sim's ``s simulated in s
wall``), in realtime the share of samples whose command was in time (arm_sim's loop
statistics, ``command_in_time_ratio``) and, when recorded, the share of fresh commands in
the bag (metrics.json ``command_freshness``); its CPU time is that of every process it
started. Prints a Markdown table: each pair's figures, their ratio (with / without) and CPU
times, the median ratio with its range, the spread between runs of the same kind (the
machine's noise), and the offline runner's real-time factor on the same scenario (the
ceiling), dated, with the load average.

    python scripts/bench_live_view.py [--scenario paper_sim] [--duration 5] [--pairs 4]
        [--mode lockstep|realtime] [--layout processes|container] [--no-record]
        [--topics /joint_states,/reference,...] [--out DIR]

``--topics``: the client subscribes to those channels only (a typical plot) instead of all;
the bridge reads only the topics a client subscribes to. The run does not wait for the
bridge, so the table gives the share of each live run's wall time during which the client
received data, the client's own CPU time (it runs in this process, on the same cores; not in
the runs' CPU time) and the load average around each pair. A second table gives each of the
run's processes' CPU time (sampled from /proc; a bridge composed into the recorder's
process shows as that process's increase, its start-up included) and the summary the 95 %
t interval of the mean ratio: the target counts as met when that interval lies above 0.9.

Where the graph has a recorder (or a container) on this host, ``--live`` composes the bridge
into that process (scripts/run_experiment.sh); with ``--no-record`` in the processes layout
it is a process of its own.
"""

import argparse
import asyncio
import json
import math
import os
from pathlib import Path
import re
import resource
import shutil
import socket
import statistics
import subprocess
import sys
import threading
import time
import uuid

import yaml

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
COMPLETE = re.compile(r'\[([\d.]+)\] \[arm_sim\]: run complete: (\d+) samples, ([\d.]+) s '
                      r'simulated in ([\d.]+) s wall')
LABELS = {'rtf': 'real-time factor', 'in_time': 'commands in time', 'fresh': 'fresh commands'}
# Lockstep, processes layout: a wait for the readers' acknowledgements that times out
# (a reader gone, see arm_sim_node.ACK_TIMEOUT_S) is a stall taken out of the wall time of
# both kinds (docs/live_view.md).
STALL = re.compile(r'did not acknowledge sample \d+ within ([\d.]+) s')
IN_TIME = re.compile(r'loop statistics: .*command_in_time_ratio ([\d.e+-]+)')
# foxglove-sdk servers accept foxglove.sdk.v1 (tests/test_foxglove_bridge.py)
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']
MARKER = 'BENCH_LIVE_VIEW_RUN'  # in the environment of every process of one run
# the run's tools before and after the loop, not in its processes' CPU during it
AROUND_THE_LOOP = ('prepare', 'bag_metrics')


def free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


async def _client(port, stop, counts, topics=None):
    """Subscribe to every advertised channel (or those of ``topics``) and count the messages,
    until ``stop``; ``counts`` gets the wall time of the first message and the client's CPU
    time (its thread's)."""
    import websockets
    started = time.thread_time()
    try:
        await _receive(websockets, port, stop, counts, topics)
    finally:
        counts['cpu'] = time.thread_time() - started


async def _receive(websockets, port, stop, counts, topics):
    while not stop.is_set():
        try:
            connection = await websockets.connect(f'ws://127.0.0.1:{port}',
                                                  subprotocols=SUBPROTOCOLS)
            break
        except OSError:
            await asyncio.sleep(0.1)
    else:
        return
    subscribed = set()
    async with connection:
        # No timeout per message (asyncio.wait_for makes a task for each): a watcher
        # closes the connection once ``stop`` is set.
        watcher = asyncio.ensure_future(_close_when(stop, connection))
        try:
            await _count(connection, counts, topics, subscribed)
        except Exception:   # the bridge stopped with the graph, or the watcher closed it
            return
        finally:
            watcher.cancel()


async def _close_when(stop, connection):
    while not stop.is_set():
        await asyncio.sleep(0.2)
    await connection.close()


async def _count(connection, counts, topics, subscribed):
    async for message in connection:
        if isinstance(message, bytes):
            counts['messages'] += 1
            counts.setdefault('first', time.time())
            continue
        message = json.loads(message)
        if message.get('op') != 'advertise':
            continue
        # as an app connecting to a running graph: subscribe once the channel is known
        await asyncio.sleep(0.2)
        fresh = [c['id'] for c in message['channels'] if c['id'] not in subscribed
                 and (topics is None or c['topic'] in topics)]
        if not fresh:
            continue
        subscribed.update(fresh)
        counts['channels'] = len(subscribed)
        await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': channel, 'channelId': channel} for channel in fresh]}))


class _CpuSampler(threading.Thread):
    """CPU s (user + system, every thread) of each process whose environment holds
    ``MARKER=marker``, sampled from /proc every ``period`` s until :meth:`finish`; a
    process's CPU after its last sample (its exit, at most ``period``) is not counted."""

    def __init__(self, marker, period=0.25):
        super().__init__(daemon=True)
        self.needle = f'{MARKER}={marker}'.encode()
        self.period = period
        self.seen = {}     # pid -> process name, or None when not the run's
        self.cpu = {}      # pid -> (name, CPU s at the last sample)
        self.done = threading.Event()

    def _process_name(self, entry):
        if self.needle not in (entry / 'environ').read_bytes().split(b'\0'):
            return None
        words = (entry / 'cmdline').read_bytes().decode(errors='replace').split('\0')
        nodes = [w for w in words if '/lib/' in w]
        if not nodes:   # bash, the ros2 wrapper, setsid
            return None
        name = nodes[0].rsplit('/', 1)[1]
        if '--nodes' in words:
            name += ' ' + words[words.index('--nodes') + 1]
        return name

    def run(self):
        tick = os.sysconf('SC_CLK_TCK')
        while not self.done.wait(self.period):
            for entry in Path('/proc').iterdir():
                if not entry.name.isdigit():
                    continue
                pid = int(entry.name)
                try:
                    if pid not in self.seen:
                        self.seen[pid] = self._process_name(entry)
                    if self.seen[pid] is not None:
                        fields = (entry / 'stat').read_text().rsplit(')', 1)[1].split()
                        self.cpu[pid] = (self.seen[pid],
                                         (int(fields[11]) + int(fields[12])) / tick)
                except (OSError, IndexError):  # gone meanwhile
                    self.seen.setdefault(pid, None)

    def finish(self):
        """Stop; return {process name: CPU s} (processes of one name summed)."""
        self.done.set()
        self.join()
        totals = {}
        for name, cpu in self.cpu.values():
            totals[name] = totals.get(name, 0.0) + cpu
        return totals


def _children_cpu_s():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(scenario, out, live, options):
    """One run; return (figures, client counts or None, CPU s of the run).

    ``figures``: 'rtf' (real-time factor), 'in_time' (realtime: share of commands in time at
    the plant), 'fresh' (recorded: share of fresh commands in the bag, else None). The CPU
    time is that of every process the run started (the nodes, the bridge, the script's
    tools), less noisy than the real-time factor on a shared machine.
    """
    environment = dict(os.environ)
    command = ['bash', str(RUN), str(scenario), '--mode', options.mode, '--layout',
               options.layout, '--out', str(out)]
    if not options.record:
        command.append('--no-record')
    counts, stop, thread = None, threading.Event(), None
    if live:
        port = free_port()
        environment['RUN_EXPERIMENT_LIVE_PORT'] = str(port)
        command.append('--live')
        counts = {'messages': 0, 'channels': 0}
        thread = threading.Thread(target=lambda: asyncio.run(
            _client(port, stop, counts, options.topics)), daemon=True)
        thread.start()
    environment[MARKER] = uuid.uuid4().hex
    sampler = _CpuSampler(environment[MARKER])
    sampler.start()
    cpu = _children_cpu_s()
    result = subprocess.run(command, env=environment, capture_output=True, text=True)
    cpu = _children_cpu_s() - cpu
    processes = sampler.finish()
    stop.set()
    if thread is not None:
        thread.join(timeout=10)
    log = (out / 'logs' / 'arm_sim.log')
    text = log.read_text() if log.exists() else ''
    found, in_time = COMPLETE.search(text), IN_TIME.search(text)
    if result.returncode != 0 or found is None or (options.mode == 'realtime'
                                                   and in_time is None):
        raise SystemExit(f'bench_live_view: the run in {out} failed (exit '
                         f'{result.returncode}); see {out / "logs"}')
    fresh = None
    if options.record:
        freshness = json.loads((out / 'metrics.json').read_text())['command_freshness']
        fresh = freshness['fresh'] / freshness['samples']
    stall = STALL.search(text)
    end, wall = float(found.group(1)), float(found.group(4))
    if counts is not None:
        # the run does not wait for the bridge: the share of its wall time the client got data
        counts['watched'] = min(1.0, max(0.0, (end - counts.get('first', end)) / wall))
    wall -= float(stall.group(1)) if stall else 0.0
    figures = {'rtf': float(found.group(3)) / wall, 'stalled': stall is not None,
               'in_time': float(in_time.group(1)) if in_time else None, 'fresh': fresh,
               'processes': processes}
    return figures, counts, cpu


def offline_factor(scenario):
    from absmc_bringup import offline
    from absmc_experiment.scenario import Scenario
    loaded = Scenario.load(str(scenario))
    start = time.perf_counter()
    trace = offline.run(loaded)
    return trace.time.size * loaded.sample_period / (time.perf_counter() - start)


def _mean_interval(values):
    """(mean, low, high): the 95 % t interval of the mean; None for fewer than 2 values."""
    from absmc_analysis.sweep_stats import interval
    found = interval(values, 0.95)
    return None if found['low'] is None else (found['mean'], found['low'], found['high'])


def _process_table(pairs):
    """Markdown: each process's CPU s during the runs (median over the pairs), without and
    with the live view, and the loop's processes in all (the tools before and after the
    loop left out)."""
    names = {}
    for pair in pairs:
        for kind in ('plain', 'live'):
            for name in pair[kind][0]['processes']:
                names.setdefault(name, None)
    lines = ['| process (CPU s over its life, start-up included; median) | without | '
             'with --live + client |',
             '|---|---|---|']

    def median(kind, pick):
        return statistics.median(pick(p[kind][0]['processes']) for p in pairs)
    for name in names:
        cells = [median(kind, lambda processes: processes.get(name, 0.0))
                 for kind in ('plain', 'live')]
        lines.append(f'| {name} | {cells[0]:.2f} | {cells[1]:.2f} |')

    def loop(processes):
        return sum(cpu for name, cpu in processes.items() if name not in AROUND_THE_LOOP)
    ratios = [loop(p['live'][0]['processes']) / loop(p['plain'][0]['processes'])
              for p in pairs]
    lines.append(f'| the loop\'s processes in all | {median("plain", loop):.2f} | '
                 f'{median("live", loop):.2f} (median ratio {statistics.median(ratios):.3f}) |')
    return '\n'.join(lines)


def _median_range(values):
    return (f'{statistics.median(values):.3f} (range {min(values):.3f} to '
            f'{max(values):.3f})')


def main(argv=None):
    parser = argparse.ArgumentParser(prog='bench_live_view', description=__doc__.split('\n')[0])
    parser.add_argument('--scenario', default='paper_sim')
    parser.add_argument('--duration', type=float, default=5.0, help='simulated s per run')
    parser.add_argument('--pairs', type=int, default=4)
    parser.add_argument('--mode', choices=('lockstep', 'realtime'), default='lockstep')
    parser.add_argument('--layout', choices=('processes', 'container'), default='processes')
    parser.add_argument('--no-record', dest='record', action='store_false')
    parser.add_argument('--topics', type=lambda text: set(text.split(',')), default=None,
                        help='comma-separated topics the client subscribes to (default: '
                        'every channel)')
    parser.add_argument('--out', default=str(ROOT / 'results' / 'bench_live_view'))
    args = parser.parse_args(argv)
    from absmc_experiment.scenario import find_scenario
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    document = yaml.safe_load(Path(find_scenario(args.scenario)).read_text())
    document['arm_sim']['ros__parameters']['duration'] = args.duration
    # a recorded run's metrics need an evaluation window inside the run
    experiment = document['experiment']['ros__parameters']
    experiment['evaluation_start'] = min(experiment['evaluation_start'], args.duration / 2)
    scenario = out / 'scenario.yaml'
    scenario.write_text(yaml.safe_dump(document))
    started = time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())
    loads = [os.getloadavg()[0]]
    pairs = []
    for index in range(args.pairs):
        factors = {}
        for live in ((False, True) if index % 2 == 0 else (True, False)):
            kind = 'live' if live else 'plain'
            print(f'bench_live_view: pair {index + 1}/{args.pairs}, {kind}', file=sys.stderr)
            run_out = out / f'{index}_{kind}'
            if run_out.exists():
                shutil.rmtree(run_out)
            factors[kind] = run(scenario, run_out, live, args)
            loads.append(os.getloadavg()[0])
        factors['load'] = f'{min(loads[-3:]):.1f}-{max(loads[-3:]):.1f}'
        pairs.append(factors)
    ceiling = offline_factor(scenario)
    figure = 'rtf' if args.mode == 'lockstep' else 'in_time'
    name = {'rtf': 'RTF', 'in_time': 'in time'}[figure]
    columns = [figure] + (['fresh'] if args.record else [])
    print(f'Live view cost, {args.scenario} shortened to {args.duration:g} s, {args.mode}, '
          f'layout {args.layout}, {"recorded" if args.record else "--no-record"}, client on '
          f'{",".join(sorted(args.topics)) if args.topics else "every channel"}, {started} '
          f'(load average {min(loads):.1f} to {max(loads):.1f} on {os.cpu_count()} CPUs)\n')
    header = ['pair', f'{name} without', f'{name} with --live + client', 'ratio']
    if args.record:
        header += ['fresh without', 'fresh with']
    header += ['RTF without', 'RTF with'] if figure != 'rtf' else []
    header += ['CPU s without', 'CPU s with', 'client messages (channels)', 'client CPU s',
               'share of the run watched', 'load average']
    print('| ' + ' | '.join(header) + ' |')
    print('|' + '---|' * len(header))
    for index, pair in enumerate(pairs):
        plain, live = pair['plain'], pair['live']
        cells = [str(index + 1), f'{plain[0][figure]:.3f}', f'{live[0][figure]:.3f}',
                 f'{live[0][figure] / plain[0][figure]:.3f}']
        if args.record:
            cells += [f'{plain[0]["fresh"]:.3f}', f'{live[0]["fresh"]:.3f}']
        if figure != 'rtf':
            cells += [f'{plain[0]["rtf"]:.3f}', f'{live[0]["rtf"]:.3f}']
        cells += [f'{plain[2]:.1f}', f'{live[2]:.1f}',
                  f'{live[1]["messages"]} ({live[1]["channels"]})',
                  f'{live[1].get("cpu", math.nan):.1f}',
                  f'{live[1]["watched"]:.2f}', pair['load']]
        print('| ' + ' | '.join(cells) + ' |')
    summary = []
    for column in dict.fromkeys(columns + ['rtf']):
        ratios = [p['live'][0][column] / p['plain'][0][column] for p in pairs]
        plain = [p['plain'][0][column] for p in pairs]
        live = [p['live'][0][column] for p in pairs]
        spread = max(max(plain) / min(plain), max(live) / min(live)) - 1.0
        summary.append(f'{LABELS[column]} with / without: median {_median_range(ratios)}, '
                       f'runs of the same kind differ by up to {100 * spread:.0f} %')
        if column == figure:
            resolved = max(ratios) - min(ratios) < 0.10
    ratios = [p['live'][0][figure] / p['plain'][0][figure] for p in pairs]
    interval = _mean_interval(ratios)
    if interval is not None:
        summary.append(f'{LABELS[figure]} with / without: mean {interval[0]:.3f}, 95 % '
                       f'interval [{interval[1]:.3f}, {interval[2]:.3f}] (t, {len(pairs)} '
                       'pairs)')
    print('\n' + _process_table(pairs))
    cpu_ratios = [p['live'][2] / p['plain'][2] for p in pairs]
    stalled = sum(p[kind][0]['stalled'] for p in pairs for kind in ('plain', 'live'))
    if stalled:
        summary.append(f'{stalled} of {2 * len(pairs)} runs stalled once waiting for '
                       'its readers to acknowledge (the stall taken out of their wall time)')
    print('\n' + '; '.join(summary) + f'. CPU time with / without: median '
          f'{_median_range(cpu_ratios)}. Offline runner (ceiling) real-time factor '
          f'{ceiling:.2f} on the same scenario.')
    if interval is None:
        print('One pair: no spread to judge the noise by.')
    else:
        print('The pairs resolve a 10 % loss.' if resolved else
              'The spread of the ratios is 10 % or more: the noise of this machine exceeds '
              'the resolution the 10 % target needs.')
        print(f'Target (under 10 % loss): {"met" if interval[1] >= 0.9 else "not shown"}: '
              f'the 95 % interval of the mean ratio starts at {interval[1]:.3f}.')
    return 0


if __name__ == '__main__':
    sys.exit(main())
