"""The metrics document (metrics.json) of a run: its one builder, and its validity (ROS-free).

The offline runner (absmc_bringup.offline), bag_metrics and report all build their document
with :func:`metrics_document`, so a run gives the same keys and values whichever path
evaluates it; each path adds only what is its own (a bag's warnings and sample counts).
"""

import json
from pathlib import Path
import sys

from absmc_experiment.metrics import ARM_METRIC_UNITS, BOX_METRIC_UNITS, compute_metrics
from absmc_experiment.metrics import METRIC_UNITS
from absmc_experiment.realism_signals import REALISM_METRIC_UNITS, realism_metrics

# The experiment section's keys that shape the metrics (besides evaluation_start).
EXPERIMENT_OPTIONS = ('disturbance_windows', 'recovery_tolerance', 'waypoint_holds')


def metrics_document(trace, evaluation_start, sample_period, scenario_name, source,
                     experiment=None, plant_status=None, realism=None, extra=None,
                     validity_reasons=()):
    """The metrics document of a run.

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace
        The run, full rate; ``trace.controller`` is recorded.
    evaluation_start : float
        Start of the evaluation window in s.
    sample_period : float
        Ts in s.
    scenario_name, source : str
        Recorded as given (source: 'offline', 'bag', 'trace', ...).
    experiment : dict, optional
        The scenario's experiment section; its EXPERIMENT_OPTIONS shape the per-arm and box
        metrics (absmc_experiment.metrics.compute_metrics' defaults where absent).
    plant_status : dict, optional
        The plant's counters (absmc_common.graph.PLANT_STATUS_LABELS); None: not known.
    realism : dict, optional
        The realism document of a plant that is not ideal (absmc_experiment.realism); an
        ideal run's document has no ``realism`` key.
    extra : dict, optional
        The path's own entries, placed after ``per_joint`` (a bag's ``samples``,
        ``bag_warnings``, ...).
    validity_reasons : sequence of str
        Reasons beyond the plant status why the run is not valid (a recording that lost
        samples).

    Returns
    -------
    dict
        ``scenario``, ``controller``, ``source``, ``sample_period`` (s), ``window`` ([start,
        end] s), ``units``, ``per_joint``, then ``extra``; for Cartesian runs
        ``per_arm_units`` and ``per_arm``, with a carried box ``box_units`` and ``box``;
        ``plant_status``, ``physical_range`` and ``validity`` (:func:`plant_status_document`);
        ``realism`` when given (and then the per-joint ``u_power_share_above_50hz``,
        absmc_experiment.realism_signals.realism_metrics).

    Raises
    ------
    ExperimentError
        From compute_metrics (a window with fewer than two samples, ...).
    """
    options = {key: (experiment or {})[key] for key in EXPERIMENT_OPTIONS
               if key in (experiment or {})}
    metrics = compute_metrics(trace, evaluation_start, **options)
    document = {
        'scenario': scenario_name,
        'controller': trace.controller,
        'source': source,
        'sample_period': sample_period,
        'window': metrics['window'],
        'units': METRIC_UNITS,
        'per_joint': metrics['per_joint'],
    }
    document.update(extra or {})
    if 'per_arm' in metrics:
        document['per_arm_units'] = ARM_METRIC_UNITS
        document['per_arm'] = metrics['per_arm']
    if 'box' in metrics:
        document['box_units'] = BOX_METRIC_UNITS
        document['box'] = metrics['box']
    document.update(plant_status_document(plant_status))
    if validity_reasons:
        validity = document['validity'] or {'ok': False, 'reasons': []}
        validity['reasons'].extend(validity_reasons)
        validity['ok'] = False
        document['validity'] = validity
    if realism is not None:
        # the chattering share, for a realistic plant's runs only (an ideal run's document
        # stays as it was)
        document['units'] = {**METRIC_UNITS, **REALISM_METRIC_UNITS}
        for name, values in realism_metrics(trace, metrics['window']).items():
            document['per_joint'][name].update(values)
        document['realism'] = realism
    return document


def plant_status_document(status):
    """The ``plant_status`` and ``physical_range`` entries of a metrics document.

    Parameters
    ----------
    status : dict or None
        The plant's counters keyed by absmc_common.graph.PLANT_STATUS_LABELS (None: not
        known, an older bag).

    Returns
    -------
    dict
        ``plant_status`` (the counters, or None) and ``physical_range``: ``ok`` (no sample
        out of the plant's physical range: a non-finite state, a current above its bound,
        a joint beyond its limits), ``out_of_range_samples`` and ``limited_commands``
        (commands beyond the drive's command limit), or None when the status is unknown;
        ``validity``: ``ok`` and ``reasons`` (one line each: why the metrics do not
        describe the controller on a physical drive, see :func:`run_validity`), or None
        when the status is unknown.
    """
    if status is None:
        return {'plant_status': None, 'physical_range': None, 'validity': None}
    out = int(status['out_of_range_samples'])
    reasons = run_validity(status)
    return {'plant_status': dict(status),
            'physical_range': {'ok': out == 0, 'out_of_range_samples': out,
                               'limited_commands': int(status['limited_commands'])},
            'validity': {'ok': not reasons, 'reasons': reasons}}


# A realtime run whose watchdog held 0 V for more than this share of its samples evaluates
# the watchdog, not the controller (a healthy run has none: command_timeout is 50 samples).
MAX_WATCHDOG_SHARE = 0.01


def run_validity(status):
    """Why a run's metrics do not describe its controller on a physical drive.

    Parameters
    ----------
    status : dict
        The plant's counters keyed by absmc_common.graph.PLANT_STATUS_LABELS.

    Returns
    -------
    list of str
        Empty for a valid run; else one line per reason: samples out of the physical
        range, the watchdog holding from the start or for more than MAX_WATCHDOG_SHARE of
        the samples, a status that does not cover the end of the run.
    """
    reasons = []
    samples = max(float(status['samples']), 1.0)
    if status['out_of_range_samples']:
        reasons.append(f'{status["out_of_range_samples"]:g} samples out of the physical range')
    if status.get('watchdog_from_start'):
        reasons.append('the watchdog held 0 V from the start (no command ever arrived)')
    elif status['watchdog_samples'] > MAX_WATCHDOG_SHARE * samples:
        reasons.append(f'the watchdog held 0 V in {status["watchdog_samples"]:g} of '
                       f'{samples:g} samples (more than {MAX_WATCHDOG_SHARE:.0%})')
    if not status.get('complete'):
        reasons.append('the run was cut: the plant status of its end was not recorded')
    return reasons


def plant_status_warnings(document):
    """One line per plant anomaly of a metrics document (out of range, limited, strays)."""
    status, physical = document.get('plant_status'), document.get('physical_range')
    if status is None:
        return []
    lines = []
    if not physical['ok']:
        lines.append(f'the plant left its physical range in {physical["out_of_range_samples"]}'
                     ' samples: the results are not those of a physical drive')
    counts = (('limited_commands', 'commands beyond the command limit (limited)'),
              ('stray_commands', 'stray commands refused (another publisher)'),
              ('rejected_commands', 'malformed commands rejected'))
    for key, text in counts:
        if status.get(key):
            lines.append(f'{text}: {status[key]:g}')
    if status.get('watchdog_from_start'):
        lines.append('the watchdog held 0 V from the start of the run')
    elif status.get('watchdog_samples'):
        lines.append(f'the watchdog held 0 V in {status["watchdog_samples"]:g} samples '
                     '(commands stopped for longer than command_timeout)')
    if not status.get('complete'):
        lines.append('the plant status of the end of the run was not recorded: its counters '
                     f'cover {status["samples"]:g} samples')
    return lines


def write_document(document, path):
    """Write a metrics document as JSON; a partial file is removed (OSError raised)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with open(path, 'w', encoding='utf-8') as stream:
            json.dump(document, stream, indent=2)
            stream.write('\n')
    except OSError:
        path.unlink(missing_ok=True)   # no half-written metrics.json left to be read
        raise


# The exit code of a metrics tool whose document says the run is not valid.
EXIT_INVALID_RUN = 3


def invalid_run_code(document, tool):
    """0, or EXIT_INVALID_RUN after one line on stderr when the run is not valid."""
    validity = document.get('validity')
    if validity is None or validity['ok']:
        return 0
    print(f'{tool}: error: the run is not valid: ' + '; '.join(validity['reasons'])
          + ' (validity.ok is false in its metrics)', file=sys.stderr)
    return EXIT_INVALID_RUN
