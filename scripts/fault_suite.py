"""Randomised fault injection into short graph runs, and a verdict on how each was handled.

Each of N runs is a copy of paper_sim shortened to 4, 6 or 8 s, through
scripts/run_experiment.sh (lockstep or realtime, processes or container layout), with one
fault from issue 13's list drawn at random (seeded) and injected at a random moment:

- ``stray_*``: a probe publishes one message on /motor_voltage_controller/commands with the
  graph's QoS, in the run's domain, at a random sample: 0 elements, NaN, 1e12 V, or one
  valid-looking extra command;
- ``kill9`` / ``sigterm``: a node (plant, controller, observer, recorder; the container in
  the container layout) gets SIGKILL or SIGTERM at a random sample;
- ``ctrl_c`` / ``ctrl_c_metrics``: SIGINT to the script's process group, as a terminal's
  Ctrl-C sends it, at a random moment, or while bag_metrics runs;
- ``malformed``: a scenario with one bad value;
- ``disk_full``: --out on a 3 MiB tmpfs;
- ``damaged_bag``: a fault-free run's bag cut or overwritten with random bytes, then fed to
  ``report`` and ``player``;
- ``none``: controls.

Per run it decides: detected (non-zero exit with a reason, or a warning or count in
metrics.json / the tools' output); wrong result with exit 0 (metrics that differ from a
fault-free lockstep baseline of the same scenario: exactly for lockstep, outside a broad
plausibility band for realtime, whose fault-free results vary 50x on a loaded machine, and
a run exit 3, not valid, counts as detected: the watchdog held or the plant left its range;
a fault that must stop the run, such as a kill, ending with exit 0; a Ctrl-C that ends in
exit 0, which happens when it reaches bag_metrics as it finishes, since bash then runs no
trap, is judged by its result like the other faults); orphans (processes of
the run still alive after the script exited: every process of a run carries a unique
marker in its environment, found through /proc); bag unreadable (absmc_analysis'
read_trace, what report and bag_metrics use, cannot read the bag; rosbags' Reader, which
needs a closed bag, is reported beside it for information). Then it prints the table::

    source scripts/env.sh && python scripts/fault_suite.py --runs 50 --seed 1

Exit code 1 if a target is missed (wrong results with exit 0, orphans and unreadable bags
must all be 0). Ctrl-C stops the suite, the run in progress and its processes.
"""

import argparse
from collections import Counter, defaultdict
from dataclasses import dataclass, field
import json
import math
import os
from pathlib import Path
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import uuid
import warnings

ROOT = Path(__file__).resolve().parents[1]
RUN = ROOT / 'scripts' / 'run_experiment.sh'
SCENARIO = ROOT / 'ros2_ws' / 'src' / 'absmc_bringup' / 'scenarios' / 'paper_sim.yaml'
MARKER = 'ABSMC_FAULT_RUN'  # environment variable that every process of a run inherits

FAULTS = {  # fault: relative weight
    'none': 2, 'stray_empty': 1, 'stray_nan': 1, 'stray_huge': 1, 'stray_extra': 1.5,
    'kill9': 1.5, 'sigterm': 1.5, 'ctrl_c': 1, 'ctrl_c_metrics': 1, 'malformed': 1.5,
    'disk_full': 1, 'damaged_bag': 1,
}
STRAY = {'stray_empty': [], 'stray_nan': [math.nan], 'stray_huge': [1e12], 'stray_extra': [0.5]}
NODES = {'plant': 'lib/arm_sim/arm_sim_node', 'controller': 'lib/absmc_controller/',
         'observer': 'lib/ndo_observer/ndo_node', 'recorder': 'lib/absmc_bringup/recorder'}
# (section, key, value) or (section, None, None): the section removed
MALFORMED = [
    ('/**', 'joint_names', []),
    ('arm_sim', 'duration', 1.0e9),
    ('arm_sim', 'duration', 0.0),
    ('arm_sim', 'duration', -1.0),
    ('absmc_controller', None, None),
    ('arm_sim', 'disturbances', ['joint_1 d9 sine amplitude=4.0 omega=1.0']),
    ('arm_sim', 'disturbances', ['joint_7 d3 sine amplitude=4.0 omega=1.0']),
    ('arm_sim', 'disturbances', ['joint_1 d3 sine amplitude=abc omega=1.0']),
    ('arm_sim', 'initial_position', [0.5, 0.1]),
    ('ndo_observer', 'gain_d3', [500.0, 1.0]),
]
REALTIME_BAND = (0.5, 2.0)  # rad: the largest plausible rms and max error of a realtime run
TIMEOUT_MARGIN = 90.0  # s a run may take beyond its simulated duration
PLANT_ANOMALIES = ('rejected_commands', 'limited_commands', 'stray_commands',
                   'out_of_range_samples', 'watchdog_from_start')
REASON_WORDS = ('error', 'interrupted', 'warning', 'refus', 'invalid', 'expected')


# --- processes ---------------------------------------------------------------------------
def marked_processes(marker):
    """Live (not zombie) processes whose environment holds ``MARKER=marker``.

    Returns
    -------
    list of (int, str)
        PID and command line of each.
    """
    needle = f'{MARKER}={marker}'.encode()
    found = []
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            if (entry / 'stat').read_text().rsplit(')', 1)[1].split()[0] == 'Z':
                continue
            if needle not in (entry / 'environ').read_bytes().split(b'\0'):
                continue
            command = (entry / 'cmdline').read_bytes().replace(b'\0', b' ').decode(
                errors='replace').strip()
        except (OSError, IndexError):  # gone meanwhile, or not ours to read
            continue
        found.append((int(entry.name), command))
    return found


def kill_marked(marker):
    """SIGKILL every process of the run (the suite's own clean-up, after the verdict)."""
    for pid, _ in marked_processes(marker):
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass


def _signal_group(process, signum):
    try:
        os.killpg(process.pid, signum)
    except OSError:
        pass


# --- probes (run as child processes, so that the suite itself stays ROS-free) -----------
PROBE = """
import json, sys, time
import rclpy
from rclpy.experimental import EventsExecutor
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray
from absmc_common import graph
from absmc_common.cdr import ClockDecoder
from absmc_ros.ros_messages import GRAPH_QOS

sample, data = int(sys.argv[1]), json.loads(sys.argv[2])
rclpy.init()
node = rclpy.create_node('fault_probe')
decoder, latest = ClockDecoder(), [-1]
def on_clock(raw):
    latest[0] = max(latest[0], decoder.decode(raw))
node.create_subscription(Clock, graph.TOPIC_CLOCK, on_clock, GRAPH_QOS, raw=True)
publisher = None
if data is not None:
    publisher = node.create_publisher(Float64MultiArray, graph.TOPIC_COMMANDS, GRAPH_QOS)
executor = EventsExecutor()
executor.add_node(node)
deadline = time.monotonic() + float(sys.argv[3])
while latest[0] < sample * 1_000_000 or (
        publisher is not None and publisher.get_subscription_count() == 0):
    if time.monotonic() > deadline:
        sys.exit(1)
    executor.spin_once(timeout_sec=0.005)
if publisher is not None:
    publisher.publish(Float64MultiArray(data=data))
    print(f'probe: published {data} at sample {latest[0] // 1_000_000}', flush=True)
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
else:
    print(f'probe: sample {latest[0] // 1_000_000} reached', flush=True)
"""


def probe(environment, sample, data, timeout):
    """Wait (in the run's domain) until ``sample``, then publish ``data`` (None: nothing).

    Returns whether the sample was reached (and the message published).
    """
    try:
        result = subprocess.run([sys.executable, '-c', PROBE, str(sample), json.dumps(data),
                                 str(timeout)], env=environment, capture_output=True,
                                text=True, timeout=timeout + 30)
    except subprocess.TimeoutExpired:
        return False
    return result.returncode == 0


# --- scenarios and judgement ---------------------------------------------------------------
def short_scenario(path, duration, malformed=None):
    """A copy of paper_sim simulating ``duration`` s (evaluation from its middle)."""
    import yaml
    document = yaml.safe_load(SCENARIO.read_text())
    document['arm_sim']['ros__parameters']['duration'] = duration
    document['experiment']['ros__parameters']['evaluation_start'] = duration / 2
    if malformed is not None:
        section, key, value = malformed
        if key is None:
            del document[section]
        else:
            document[section]['ros__parameters'][key] = value
    path.write_text(yaml.safe_dump(document))
    return path


def metrics_flags(metrics):
    """What metrics.json says went wrong: warnings, and non-zero counts of the plant."""
    flags = [str(w) for w in metrics.get('bag_warnings', [])
             if 'a realtime run' not in str(w)]  # said of every realtime bag
    flags += [str(w) for w in metrics.get('warnings', [])]
    status = metrics.get('plant_status') or {}
    for key in PLANT_ANOMALIES:  # 'samples', 'complete', 'watchdog_samples' are not
        if isinstance(status, dict) and status.get(key):
            flags.append(f'plant_status.{key} = {status[key]:g}')
    if metrics.get('commands_left_out'):
        flags.append(f'commands_left_out = {metrics["commands_left_out"]}')
    return flags


def differs(metrics, baseline, mode):
    """Why ``metrics`` is not the fault-free result (empty: it is)."""
    reasons = []
    for joint, values in baseline['per_joint'].items():
        got = metrics.get('per_joint', {}).get(joint)
        if got is None:
            return [f'{joint} missing']
        for key in ('rms_error', 'max_error'):
            value = got.get(key)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                reasons.append(f'{joint}.{key} = {value}')
            elif mode == 'lockstep' and not math.isclose(value, values[key], rel_tol=1e-6):
                reasons.append(f'{joint}.{key} {value:.3g}, fault-free {values[key]:.3g}')
            elif mode == 'realtime' and value > REALTIME_BAND[key == 'max_error']:
                reasons.append(f'{joint}.{key} {value:.3g} rad, outside the realtime band')
    return reasons


def bag_readability(bag):
    """(absmc_analysis error or None, rosbags error or None) for a bag folder."""
    def first_line(error):
        return f'{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ""}'
    absmc = rosbags = None
    with warnings.catch_warnings():  # a cut bag's warnings are expected here
        warnings.simplefilter('ignore')
        try:
            from absmc_analysis.bag_reader import read_trace
            read_trace(bag)
        except Exception as error:  # any failure is the verdict
            absmc = first_line(error)
        try:
            from rosbags.rosbag2 import Reader
            with Reader(bag) as reader:
                for _ in reader.messages():
                    pass
        except Exception as error:
            rosbags = first_line(error)
    return absmc, rosbags


def reason_line(text):
    """The last line of ``text`` that gives a reason, or ''."""
    lines = [line for line in text.splitlines()
             if any(word in line.lower() for word in REASON_WORDS)]
    return lines[-1][:200] if lines else ''


@dataclass
class Verdict:
    index: int
    fault: str
    setting: str
    detail: str = ''
    code: object = None
    injected: bool = True
    detected: bool = False
    wrong: bool = False
    orphans: list = field(default_factory=list)
    unreadable: str = ''
    rosbags: str = ''
    traceback: bool = False
    note: str = ''


# --- the suite -----------------------------------------------------------------------------
class Suite:

    def __init__(self, out, seed, domain):
        self.out = out
        self.random = random.Random(seed)
        self.environment = {**os.environ, 'ROS_DOMAIN_ID': str(domain)}
        self.environment.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
        self.baselines = {}
        self.current = None  # (process, marker) of the run in progress
        self.mounts = []

    # one run of the script, with an injection running beside it
    def graph_run(self, out, scenario, mode, layout, duration, inject=None, log=None):
        marker = uuid.uuid4().hex
        environment = {**self.environment, MARKER: marker}
        process = subprocess.Popen(
            ['bash', str(RUN), str(scenario), '--mode', mode, '--layout', layout, '--out',
             str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env=environment, start_new_session=True)
        self.current = (process, marker)
        injected = {}
        thread = None
        if inject is not None:
            thread = threading.Thread(target=inject, args=(process, out, environment, injected),
                                      daemon=True)
            thread.start()
        hung = False
        try:
            stdout, stderr = process.communicate(timeout=duration + TIMEOUT_MARGIN)
        except subprocess.TimeoutExpired:
            hung = True  # as a user would: Ctrl-C, then give it time to stop
            _signal_group(process, signal.SIGINT)
            try:
                stdout, stderr = process.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                _signal_group(process, signal.SIGKILL)
                stdout, stderr = process.communicate()
        if thread is not None:
            thread.join(timeout=60)
        orphans = marked_processes(marker)
        kill_marked(marker)
        self.current = None
        (log or out.with_name(out.name + '.out')).write_text(
            f'exit {process.returncode}\n--- stdout\n{stdout}--- stderr\n{stderr}')
        return dict(code=process.returncode, stdout=stdout, stderr=stderr, hung=hung,
                    orphans=orphans, injected=injected, marker=marker)

    def baseline(self, duration):
        """Metrics of a fault-free lockstep run of the scenario (deterministic)."""
        if duration not in self.baselines:
            out = self.out / f'baseline_{duration:g}'
            shutil.rmtree(out, ignore_errors=True)
            scenario = short_scenario(self.out / f'paper_sim_{duration:g}.yaml', duration)
            result = self.graph_run(out, scenario, 'lockstep', 'processes', duration)
            if result['code'] != 0:
                raise RuntimeError(f'the fault-free baseline of {duration} s failed: '
                                   f'{reason_line(result["stderr"])} ({out})')
            self.baselines[duration] = (json.loads((out / 'metrics.json').read_text()),
                                        out / 'bag')
        return self.baselines[duration]

    def one(self, index):
        fault = self.random.choices(list(FAULTS), weights=list(FAULTS.values()))[0]
        duration = self.random.choice([4.0, 6.0, 8.0])
        mode = self.random.choice(['lockstep', 'realtime'])
        layout = self.random.choice(['processes', 'container'])
        work = self.out / f'{index:03d}_{fault}'
        shutil.rmtree(work, ignore_errors=True)
        work.mkdir(parents=True)
        verdict = Verdict(index, fault, f'{mode[:4]}/{layout[:4]}/{duration:g}s',
                          injected=fault != 'none')
        if fault == 'damaged_bag':
            return self.damaged_bag(verdict, work, duration)
        scenario = short_scenario(work / 'scenario.yaml', duration)
        out = work / 'run'
        inject = None
        last_sample = int(duration * 1000) - 300
        sample = self.random.randint(200, last_sample)
        if fault in STRAY:
            verdict.detail = f'{STRAY[fault]} at sample {sample}'

            def stray(process, out, environment, injected):
                injected['done'] = probe(environment, sample, STRAY[fault],
                                         duration + TIMEOUT_MARGIN)
            inject = stray
        elif fault in ('kill9', 'sigterm'):
            node = 'plant' if layout == 'container' else self.random.choice(list(NODES))
            signum = signal.SIGKILL if fault == 'kill9' else signal.SIGTERM
            where = 'lib/absmc_bringup/graph_container' if layout == 'container' \
                else NODES[node]
            verdict.detail = f'{"container" if layout == "container" else node} ' \
                             f'at sample {sample}'

            def kill(process, out, environment, injected):
                if not probe(environment, sample, None, duration + TIMEOUT_MARGIN):
                    return
                for pid, command in marked_processes(environment[MARKER]):
                    if where in command and 'ros2 run' not in command:
                        os.kill(pid, signum)
                        injected['done'] = True
            inject = kill
        elif fault == 'ctrl_c':
            delay = self.random.uniform(0.5, duration + 8.0)
            verdict.detail = f'after {delay:.1f} s'

            def interrupt(process, out, environment, injected):
                end = time.monotonic() + delay
                while process.poll() is None and time.monotonic() < end:
                    time.sleep(0.01)
                if process.poll() is None:
                    _signal_group(process, signal.SIGINT)
                    injected['done'] = True
            inject = interrupt
        elif fault == 'ctrl_c_metrics':
            verdict.detail = 'while bag_metrics runs'

            pause = self.random.uniform(0.0, 1.0)

            def interrupt_metrics(process, out, environment, injected):
                while process.poll() is None:
                    if any('bag_metrics' in command
                           for _, command in marked_processes(environment[MARKER])):
                        time.sleep(pause)
                        _signal_group(process, signal.SIGINT)
                        injected['done'] = True
                        return
                    time.sleep(0.02)
            inject = interrupt_metrics
        elif fault == 'malformed':
            bad = self.random.choice(MALFORMED)
            verdict.detail = f'{bad[0]}.{bad[1]} = {bad[2]!r}' if bad[1] else f'no {bad[0]}'
            scenario = short_scenario(work / 'scenario.yaml', duration, bad)
        elif fault == 'disk_full':
            out = work / 'tmpfs' / 'run'
            out.parent.mkdir()
            mounted = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=3m', 'tmpfs',
                                      str(out.parent)], capture_output=True, text=True)
            if mounted.returncode != 0:
                verdict.injected = False
                verdict.note = f'not injected: mount failed: {mounted.stderr.strip()}'
                return verdict
            self.mounts.append(out.parent)
            verdict.detail = '3 MiB tmpfs as --out'
        try:
            result = self.graph_run(out, scenario, mode, layout, duration, inject,
                                    work / 'run.out')
        finally:
            if fault == 'disk_full':
                subprocess.run(['umount', '-l', str(out.parent)], capture_output=True)
                self.mounts.remove(out.parent)
        return self.judge(verdict, result, out, duration, mode)

    def judge(self, verdict, result, out, duration, mode):
        fault, code, err = verdict.fault, result['code'], result['stderr']
        verdict.code = code
        verdict.orphans = result['orphans']
        verdict.traceback = 'Traceback' in err or 'Traceback' in result['stdout']
        if fault in STRAY or fault in ('kill9', 'sigterm', 'ctrl_c', 'ctrl_c_metrics'):
            if not result['injected'].get('done'):
                verdict.injected = False
                verdict.note = 'not injected (the run ended first)'
        reason = reason_line(err)
        metrics_file = out / 'metrics.json'
        metrics = json.loads(metrics_file.read_text()) if code == 0 and \
            metrics_file.exists() else None
        flags = metrics_flags(metrics) if metrics else []
        if result['hung']:
            verdict.note = f'hung: interrupted after {duration + TIMEOUT_MARGIN:g} s; '
        if code != 0:
            verdict.detected = bool(reason) and not result['hung']
            verdict.note += reason or f'exit {code} with no reason on stderr'
            if fault in ('ctrl_c', 'ctrl_c_metrics') and verdict.injected:
                verdict.detected = code == 130 and 'interrupted' in err
        elif flags:
            verdict.detected = True
            verdict.note += '; '.join(flags)[:200]
        if code == 0 and verdict.injected and fault in ('kill9', 'sigterm', 'malformed',
                                                        'disk_full'):
            verdict.wrong = True  # such a fault must stop the run
            verdict.note += ' exit 0 despite the fault'
        elif code == 0 and not flags:
            if fault in ('ctrl_c', 'ctrl_c_metrics') and verdict.injected:
                # bash runs no trap when the foreground tool took the SIGINT and exited 0
                # (it had finished): judged by the result, which must be the fault-free one.
                verdict.note += 'Ctrl-C when the work was done; '
            if metrics is None:
                verdict.wrong = True
                verdict.note += ' exit 0 without metrics.json'
            else:
                baseline, _ = self.baseline(duration)
                reasons = differs(metrics, baseline, mode)
                verdict.wrong = bool(reasons)
                same = 'same result as fault-free' if verdict.injected else ''
                verdict.note += '; '.join(reasons)[:200] or same
        if code != 0 and fault == 'none':
            verdict.note = 'FALSE ALARM: ' + verdict.note
        bag = out / 'bag'
        if bag.is_dir() and any(bag.iterdir()):
            verdict.unreadable, verdict.rosbags = bag_readability(bag)
        return verdict

    def damaged_bag(self, verdict, work, duration):
        baseline, bag = self.baseline(duration)
        damaged = work / 'bag'
        shutil.copytree(bag, damaged)
        mcap = next(damaged.glob('*.mcap'))
        data = bytearray(mcap.read_bytes())
        if self.random.random() < 0.5:
            keep = self.random.uniform(0.05, 0.95)
            mcap.write_bytes(data[:int(len(data) * keep)])
            verdict.detail = f'cut to {keep:.0%}'
        else:
            flips = self.random.randint(1, 40)
            for _ in range(flips):
                at = self.random.randrange(len(data) - 64)
                data[at:at + 64] = self.random.randbytes(64)
            mcap.write_bytes(bytes(data))
            verdict.detail = f'{flips} x 64 random bytes'
        marker = uuid.uuid4().hex
        environment = {**self.environment, MARKER: marker}
        outputs, codes = [], []
        report = work / 'report'
        commands = [['ros2', 'run', 'absmc_analysis', 'report', str(damaged), '--out',
                     str(report), '--scenario', str(self.out / f'paper_sim_{duration:g}.yaml')],
                    ['ros2', 'run', 'absmc_bringup', 'player', str(damaged),
                     '--as-fast-as-possible']]
        for command in commands:
            try:
                result = subprocess.run(command, capture_output=True, text=True, timeout=300,
                                        env=environment)
                codes.append(result.returncode)
                outputs.append(result.stdout + result.stderr)
            except subprocess.TimeoutExpired:
                codes.append('timeout')
                outputs.append('timeout')
        verdict.orphans = marked_processes(marker)
        kill_marked(marker)
        verdict.code = '/'.join(str(c) for c in codes)
        verdict.traceback = any('Traceback' in text for text in outputs)
        said = [reason_line(text) for text in outputs]
        # harmless damage: the report's metrics equal the intact bag's
        metrics = report / 'metrics.json'
        same = codes[0] == 0 and metrics.exists() and not differs(
            json.loads(metrics.read_text()), baseline, 'lockstep')
        verdict.detected = all(bool(s) for s in said)
        silent = [name for name, code, s in zip(('report', 'player'), codes, said)
                  if code == 0 and not s]
        verdict.wrong = bool(silent) and not same
        verdict.note = ('silent: ' + ', '.join(silent) + '; ' if verdict.wrong else '') + \
            ' | '.join(s for s in said if s)[:200] + (' (damage harmless)' if same else '')
        return verdict

    def cleanup(self):
        if self.current is not None:
            process, marker = self.current
            _signal_group(process, signal.SIGINT)
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pass
            kill_marked(marker)
        for mount in self.mounts:
            subprocess.run(['umount', '-l', str(mount)], capture_output=True)


def table(verdicts):
    """The summary, the per-fault breakdown and the runs that missed a target."""
    injected = [v for v in verdicts if v.injected and v.fault != 'none']
    totals = {
        'runs': len(verdicts),
        'faults injected': len(injected),
        'detected': sum(v.detected for v in injected),
        'wrong result, exit 0 (target 0)': sum(v.wrong for v in verdicts),
        'orphans (target 0)': sum(len(v.orphans) for v in verdicts),
        'bags unreadable (target 0)': sum(bool(v.unreadable) for v in verdicts
                                          if v.fault != 'damaged_bag'),
        'controls failed': sum(v.fault == 'none' and v.code != 0 for v in verdicts),
        'tracebacks': sum(v.traceback for v in verdicts),
        'bags rosbags cannot read (info)': sum(bool(v.rosbags) for v in verdicts
                                               if v.fault != 'damaged_bag'),
    }
    lines = [f'{name:34s} {value:4d}' for name, value in totals.items()]
    lines.append('')
    lines.append(f'{"fault":15s} {"runs":>4s} {"inj":>4s} {"det":>4s} {"wrong":>5s} '
                 f'{"orph":>4s} {"unrd":>4s}')
    per = defaultdict(list)
    for v in verdicts:
        per[v.fault].append(v)
    for fault in FAULTS:
        group = per.get(fault, [])
        if group:
            lines.append(
                f'{fault:15s} {len(group):4d} {sum(v.injected for v in group):4d} '
                f'{sum(v.detected for v in group if v.injected):4d} '
                f'{sum(v.wrong for v in group):5d} {sum(len(v.orphans) for v in group):4d} '
                f'{sum(bool(v.unreadable) for v in group):4d}')
    missed = totals['wrong result, exit 0 (target 0)'] + totals['orphans (target 0)'] + \
        totals['bags unreadable (target 0)']
    return '\n'.join(lines), missed


def row(v):
    marks = ''.join(mark for flag, mark in ((v.detected, 'D'), (v.wrong, 'W'),
                                            (v.orphans, 'O'), (v.unreadable, 'U'),
                                            (v.traceback, 'T')) if flag)
    text = f'{v.index:3d} {v.fault:14s} {v.setting:16s} {str(v.code):>7s} {marks:5s} ' \
           f'{v.detail} :: {v.note.strip()}'
    if v.orphans:
        text += ' ORPHANS: ' + '; '.join(f'{pid} {cmd[:80]}' for pid, cmd in v.orphans)
    if v.unreadable:
        text += f' UNREADABLE: {v.unreadable}'
    return text


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--runs', type=int, default=50)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--out', type=Path, default=None,
                        help='folder for the runs (default: a new temporary folder)')
    parser.add_argument('--faults', default='',
                        help='comma-separated faults to draw from (default: all)')
    options = parser.parse_args(argv)
    if options.runs < 1:
        parser.error(f'--runs: expected at least 1, got {options.runs}')
    if options.faults:
        unknown = set(options.faults.split(',')) - set(FAULTS)
        if unknown:
            parser.error(f'--faults: unknown {sorted(unknown)}; expected some of '
                         f'{", ".join(FAULTS)}')
        for name in list(FAULTS):
            if name not in options.faults.split(','):
                del FAULTS[name]
    out = options.out or Path(tempfile.mkdtemp(prefix='fault_suite_'))
    out.mkdir(parents=True, exist_ok=True)
    suite = Suite(out.resolve(), options.seed,
                  int(os.environ.get('ROS_DOMAIN_ID') or 200 + os.getpid() % 30))
    verdicts = []
    # Started in the background (nohup ... &), this process has SIGINT ignored, and so
    # would every run_experiment.sh it starts: no trap of theirs could catch a Ctrl-C.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    previous = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        for index in range(options.runs):
            verdict = suite.one(index)
            verdicts.append(verdict)
            print(row(verdict), flush=True)
    except KeyboardInterrupt:
        print(f'fault_suite: interrupted after {len(verdicts)} runs; stopping the run in '
              'progress', file=sys.stderr, flush=True)
        suite.cleanup()
        return 130
    except RuntimeError as error:
        suite.cleanup()
        print(f'fault_suite: error: {error}', file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    summary, missed = table(verdicts)
    print(summary)
    counts = Counter(v.fault for v in verdicts)
    print(f'seed {options.seed}, {len(verdicts)} runs ({dict(counts)}); runs in {out}')
    return 1 if missed else 0


if __name__ == '__main__':
    sys.exit(main())
