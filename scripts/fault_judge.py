"""Judging for scripts/fault_suite.py: what a run's metrics and output say, the verdict of
each run, and the suite's table. Imported by fault_suite.py (beside it).
"""

from collections import defaultdict
from dataclasses import dataclass, field
import math
import warnings

from fault_inject import FAULTS

REALTIME_BAND = (0.5, 2.0)  # rad: the largest plausible rms and max error of a realtime run
PLANT_ANOMALIES = ('rejected_commands', 'limited_commands', 'stray_commands',
                   'out_of_range_samples', 'watchdog_from_start')
REASON_WORDS = ('error', 'interrupted', 'warning', 'refus', 'invalid', 'expected')


# --- judgement ----------------------------------------------------------------------------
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
