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

The faults and their injection are fault_inject.py's, the judging and the table
fault_judge.py's (both beside this script); this module runs the suite.
"""

import argparse
from collections import Counter
import json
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

# the sibling modules, also when a test loads this file by its path
sys.path.insert(0, str(Path(__file__).resolve().parent))
from fault_inject import (FAULTS, kill_marked, MALFORMED, marked_processes,  # noqa: E402
                          MARKER, NODES, probe, RUN, short_scenario, signal_group, STRAY)
from fault_judge import (bag_readability, differs, metrics_flags, reason_line,  # noqa: E402
                         row, table, Verdict)

TIMEOUT_MARGIN = 90.0  # s a run may take beyond its simulated duration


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
            signal_group(process, signal.SIGINT)
            try:
                stdout, stderr = process.communicate(timeout=60)
            except subprocess.TimeoutExpired:
                signal_group(process, signal.SIGKILL)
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
                    signal_group(process, signal.SIGINT)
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
                        signal_group(process, signal.SIGINT)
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
            signal_group(process, signal.SIGINT)
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                pass
            kill_marked(marker)
        for mount in self.mounts:
            subprocess.run(['umount', '-l', str(mount)], capture_output=True)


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
