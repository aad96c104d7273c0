"""The cost of the live view: lockstep real-time factor without and with ``--live``.

Alternates pairs of runs of one scenario (shortened), ``--no-record``: one without the
Foxglove bridge, one with ``--live`` and a WebSocket client subscribed to every channel the
bridge advertises (the order swaps every pair, so a drift of the machine's load hits both
kinds alike). The real-time factor of a run is arm_sim's ``s simulated in s wall``; its CPU
time is that of every process it started. Prints a Markdown table: each pair's factors,
their ratio (with / without) and CPU times, the median ratio
with its range, the spread between runs of the same kind (the machine's noise), and the
offline runner's real-time factor on the same scenario (the ceiling), dated, with the load
average.

    python scripts/bench_live_view.py [--scenario paper_sim] [--duration 5] [--pairs 4]
                                      [--out DIR]
"""

import argparse
import asyncio
import json
import os
from pathlib import Path
import re
import resource
import socket
import statistics
import subprocess
import sys
import threading
import time

import yaml

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
COMPLETE = re.compile(r'run complete: (\d+) samples, ([\d.]+) s simulated in ([\d.]+) s wall')
# foxglove-sdk servers accept foxglove.sdk.v1 (tests/test_foxglove_bridge.py)
SUBPROTOCOLS = ['foxglove.websocket.v1', 'foxglove.sdk.v1']


def free_port():
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


async def _client(port, stop, counts):
    """Subscribe to every advertised channel and count the messages, until ``stop``."""
    import websockets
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
        while not stop.is_set():
            try:
                message = await asyncio.wait_for(connection.recv(), 0.5)
            except asyncio.TimeoutError:
                continue
            except Exception:   # the bridge stopped with the graph
                return
            if isinstance(message, bytes):
                counts['messages'] += 1
                continue
            message = json.loads(message)
            if message.get('op') != 'advertise':
                continue
            # as an app connecting to a running graph: subscribe once the channel is known
            await asyncio.sleep(0.2)
            fresh = [c['id'] for c in message['channels'] if c['id'] not in subscribed]
            subscribed.update(fresh)
            counts['channels'] = len(subscribed)
            await connection.send(json.dumps({'op': 'subscribe', 'subscriptions': [
                {'id': channel, 'channelId': channel} for channel in fresh]}))


def _children_cpu_s():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(scenario, out, live):
    """One run; return (real-time factor, client counts or None, CPU s of the run).

    The CPU time is that of every process the run started (the nodes, the bridge, the
    script's tools), less noisy than the real-time factor on a shared machine.
    """
    environment = dict(os.environ)
    command = ['bash', str(RUN), str(scenario), '--no-record', '--out', str(out)]
    counts, stop, thread = None, threading.Event(), None
    if live:
        port = free_port()
        environment['RUN_EXPERIMENT_LIVE_PORT'] = str(port)
        command.append('--live')
        counts = {'messages': 0, 'channels': 0}
        thread = threading.Thread(target=lambda: asyncio.run(_client(port, stop, counts)),
                                  daemon=True)
        thread.start()
    cpu = _children_cpu_s()
    result = subprocess.run(command, env=environment, capture_output=True, text=True)
    cpu = _children_cpu_s() - cpu
    stop.set()
    if thread is not None:
        thread.join(timeout=10)
    log = (out / 'logs' / 'arm_sim.log')
    found = COMPLETE.search(log.read_text()) if log.exists() else None
    if result.returncode != 0 or found is None:
        raise SystemExit(f'bench_live_view: the run in {out} failed (exit '
                         f'{result.returncode}); see {out / "logs"}')
    return float(found.group(2)) / float(found.group(3)), counts, cpu


def offline_factor(scenario):
    from absmc_bringup import offline
    from absmc_experiment.scenario import Scenario
    loaded = Scenario.load(str(scenario))
    start = time.perf_counter()
    trace = offline.run(loaded)
    return trace.time.size * loaded.sample_period / (time.perf_counter() - start)


def main(argv=None):
    parser = argparse.ArgumentParser(prog='bench_live_view', description=__doc__.split('\n')[0])
    parser.add_argument('--scenario', default='paper_sim')
    parser.add_argument('--duration', type=float, default=5.0, help='simulated s per run')
    parser.add_argument('--pairs', type=int, default=4)
    parser.add_argument('--out', default=str(ROOT / 'results' / 'bench_live_view'))
    args = parser.parse_args(argv)
    from absmc_experiment.scenario import find_scenario
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    document = yaml.safe_load(Path(find_scenario(args.scenario)).read_text())
    document['arm_sim']['ros__parameters']['duration'] = args.duration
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
            factors[kind] = run(scenario, out / f'{index}_{kind}', live)
            loads.append(os.getloadavg()[0])
        pairs.append(factors)
    ceiling = offline_factor(scenario)
    plain = [p['plain'][0] for p in pairs]
    live = [p['live'][0] for p in pairs]
    ratios = [w / wo for w, wo in zip(live, plain)]
    print(f'Live view cost, {args.scenario} shortened to {args.duration:g} s, lockstep, '
          f'--no-record, {started} (load average {min(loads):.1f} to {max(loads):.1f} on '
          f'{os.cpu_count()} CPUs)\n')
    print('| pair | RTF without | RTF with --live + client | ratio | CPU s without | CPU s with '
          '| client messages (channels) |')
    print('|---|---|---|---|---|---|---|')
    for index, (pair, ratio) in enumerate(zip(pairs, ratios)):
        counts = pair['live'][1]
        print(f'| {index + 1} | {pair["plain"][0]:.3f} | {pair["live"][0]:.3f} | '
              f'{ratio:.3f} | {pair["plain"][2]:.1f} | {pair["live"][2]:.1f} | '
              f'{counts["messages"]} ({counts["channels"]}) |')
    cpu_ratios = [p['live'][2] / p['plain'][2] for p in pairs]
    spread = max(max(plain) / min(plain), max(live) / min(live)) - 1.0
    print(f'\nMedian ratio {statistics.median(ratios):.3f} (range {min(ratios):.3f} to '
          f'{max(ratios):.3f}); runs of the same kind differ by up to {100 * spread:.0f} %; '
          f'offline runner (ceiling) real-time factor {ceiling:.2f} on the same scenario. '
          f'CPU time of the run with / without: median {statistics.median(cpu_ratios):.3f} '
          f'(range {min(cpu_ratios):.3f} to {max(cpu_ratios):.3f}).')
    resolved = max(ratios) - min(ratios) < 0.10
    print('The pairs resolve a 10 % loss.' if resolved else
          'The spread of the ratios is 10 % or more: the noise of this machine exceeds the '
          'resolution the 10 % target needs.')
    return 0


if __name__ == '__main__':
    sys.exit(main())
