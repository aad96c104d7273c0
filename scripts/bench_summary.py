"""Summarise scripts/bench_loop.sh's runs as a Markdown table (see that script)."""

import json
from pathlib import Path
import re
import sys
import time

import yaml

LOCKSTEP = re.compile(r'run complete: (\d+) samples, ([\d.]+) s simulated in ([\d.]+) s wall')
STATISTICS = re.compile(r'loop statistics: (.*)$', re.MULTILINE)
PER_SAMPLE_TOPICS = ('/clock', '/joint_states', '/motor_states', '/disturbances/true')


def _arm_log(run):
    log = run / 'logs' / 'arm_sim.log'
    return log.read_text() if log.exists() else ''


def _bag_counts(run):
    metadata = run / 'bag' / 'metadata.yaml'
    if not metadata.exists():
        return {}
    info = yaml.safe_load(metadata.read_text())['rosbag2_bagfile_information']
    return {entry['topic_metadata']['name']: entry['message_count']
            for entry in info['topics_with_message_count']}


def _drops(run, samples):
    """Messages arm_sim sent on its per-sample topics that the bag does not hold."""
    counts = _bag_counts(run)
    if not counts:
        return 'no bag'
    return str(sum(max(samples - counts.get(topic, 0), 0) for topic in PER_SAMPLE_TOPICS))


def _exact_fresh(run):
    """Share of samples whose applied command was computed from the sample before, from the
    bag (metrics.json's command_freshness, absmc_analysis.freshness)."""
    metrics = run / 'metrics.json'
    if not metrics.exists():
        return 'no metrics'
    freshness = json.loads(metrics.read_text()).get('command_freshness')
    return f'{100 * freshness["fresh_ratio"]:.1f} %' if freshness else 'n/a'


def _offline_ceiling(scenario):
    from absmc_bringup import offline
    from absmc_experiment.scenario import Scenario
    loaded = Scenario.load(str(scenario))
    start = time.perf_counter()
    trace = offline.run(loaded)
    return trace.time.size / (time.perf_counter() - start)


def main(out):
    out = Path(out)
    ceiling = _offline_ceiling(out / 'scenario.yaml')
    print(f'Offline runner (ceiling): {ceiling:.0f} steps/s, real-time factor '
          f'{ceiling / 1000:.2f} at 1 kHz.\n')
    print('| layout | mode | real-time factor | mean rate (Hz) | fresh commands (bag) | '
          'command in time (plant) | latency p50 / p99 / max (ms) | periods missed | '
          'recorder drops | graph / ceiling |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for layout in ('processes', 'container'):
        for mode in ('lockstep', 'realtime'):
            run = out / f'{mode}_{layout}'
            log = _arm_log(run)
            done = LOCKSTEP.search(log)
            if not done:
                print(f'| {layout} | {mode} | failed: see {run}/logs | | | | | | | |')
                continue
            samples, simulated, wall = int(done[1]), float(done[2]), float(done[3])
            factor = simulated / wall
            rate = samples / wall
            fresh = latency = missed = ''
            stats = STATISTICS.search(log)
            if mode == 'realtime' and stats:
                values = dict(item.rsplit(' ', 1) for item in stats[1].split(', '))
                fresh = f'{100 * float(values["command_in_time_ratio"]):.1f} %'
                latency = ' / '.join(f'{1e3 * float(values[k]):.2f}' for k in (
                    'latency_p50_s', 'latency_p99_s', 'latency_max_s'))
                missed = values['periods_missed']
            print(f'| {layout} | {mode} | {factor:.2f} | {rate:.0f} | {_exact_fresh(run)} | '
                  f'{fresh} | {latency} | {missed} | {_drops(run, samples)} | '
                  f'{rate / ceiling:.2f} |')
    metrics = out / 'lockstep_processes' / 'metrics.json'
    if metrics.exists():
        joint = next(iter(json.loads(metrics.read_text())['per_joint'].values()))
        print(f'\nLockstep graph max|e| over the window: {joint["max_error"]:.3e} rad.')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1]))
