"""Figures of runs on a realistic plant: measured against true, effort spectrum, stick-slip.

Drawn by the report for a run whose plant is not ideal (its trace holds the sensors'
``measured_*`` beside the truth, or its metrics.json a ``realism`` section), and by compare
for two or more such runs; the numbers come from :mod:`absmc_experiment.realism_signals`.
Matplotlib's Agg backend through :mod:`absmc_analysis.plots`, no pyplot.

- ``measured_vs_true.png`` / ``measurement_error.png``: per joint, the true and measured
  position, velocity and current, and measured - true, over a short zoom around a
  reference reversal (:func:`absmc_experiment.realism_signals.zoom_span`);
- ``effort_spectrum.png``: per joint, u(t) over the evaluation window and its one-sided
  amplitude spectrum (Hann window, log axes), the chattering band (above
  CHATTER_BAND_HZ) shaded and its share of the power stated;
- ``stick_slip.png``: per joint, true velocity and tracking error around the first few
  reversals of the reference velocity, stacked on t - t_r and sign-normalised (each drawn
  as a reversal from positive to negative velocity), so stiction's flat spots line up;
- compare: ``overlay_stick_slip.png`` (every run at the same reversal) and
  ``overlay_spectrum.png``.
"""

import numpy as np

from absmc_analysis import plots
from absmc_experiment import realism_signals as signals

STACKED_REVERSALS = 4
ZOOM_WIDTH = 0.2     # s


def _rows_figure(rows, columns, panel_height=None, panel_width=4.6):
    # a row per joint: lower rows for the dual arm's 14 so the figure stays readable
    panel_height = panel_height or (2.0 if rows <= 3 else 1.6)
    figure, axes = plots._figure(rows, columns, panel_height, panel_width, sharex=False)
    figure.subplots_adjust(wspace=0.42)     # room for each column's y label
    return figure, axes


def _label_joint(ax, name, what):
    ax.set_ylabel(f'{name}\n{what}' if name else what)


def plot_measured(trace, path, window_start=None, title='', error=False):
    """True and measured q, dq, i per joint over a zoom (error=True: measured - true).

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace
        With ``measured_*`` (:func:`absmc_experiment.realism_signals.measured_pairs`).
    path : Path
        PNG to write.
    window_start : float, optional
        Evaluation start in s: the zoom lies in the window; the RMS errors stated are over it.
    error : bool
        Draw measured - true instead of the two signals.
    """
    pairs = signals.measured_pairs(trace)
    names = trace.joint_names
    start, end = signals.zoom_span(trace, window_start, ZOOM_WIDTH)
    zoom = signals.window_mask(trace.time, start, end)
    rms = signals.measurement_error_rms(trace, window_start)
    t = np.asarray(trace.time, float)[zoom]
    figure, axes = _rows_figure(len(names), len(pairs))
    for j, name in enumerate(names):
        for c, (label, unit, true, measured) in enumerate(pairs):
            ax = axes[j, c]
            if error:
                ax.plot(t, measured[zoom, j] - true[zoom, j], color='C3', linewidth=0.9,
                        drawstyle='steps-post')
                ax.axhline(0.0, color='0.8', linewidth=0.6)
                ax.set_title(f'RMS {rms[label][1][j]:.3g} {unit} over the window',
                             fontsize='small')
                _label_joint(ax, name if c == 0 else '',
                             f'{label.split()[-1]} meas. - true ({unit})')
            else:
                ax.plot(t, true[zoom, j], color='k', linewidth=1.0, label='true')
                ax.plot(t, measured[zoom, j], color='C1', linewidth=0.8,
                        drawstyle='steps-post', label='measured')
                _label_joint(ax, name if c == 0 else '', f'{label} ({unit})')
            if j == len(names) - 1:
                ax.set_xlabel('t (s)')
            if j == 0 and not error:
                ax.legend(loc='best', fontsize='small')
    what = 'Measurement error (measured - true)' if error else 'Measured and true signals'
    figure.suptitle((title or what) + f', zoom t = {start:.3f} .. {end:.3f} s')
    return plots.save(figure, path)


def _spectrum_axes(ax, nyquist, share=None):
    ax.set_xscale('log')
    ax.set_yscale('log')
    ax.set_xlim(right=nyquist)
    ax.axvspan(signals.CHATTER_BAND_HZ, nyquist, color='C3', alpha=0.08)
    ax.axvline(signals.CHATTER_BAND_HZ, color='C3', linestyle=':', linewidth=0.8)
    ax.set_xlabel('f (Hz)')
    ax.grid(True, which='major', alpha=0.3)
    if share is not None:
        ax.set_title(f'power above {signals.CHATTER_BAND_HZ:g} Hz: {100 * share:.3g} %',
                     fontsize='small')


def _positive(frequency, amplitude):
    """Bins drawable on log axes (f > 0, amplitude > 0)."""
    keep = (frequency > 0.0) & (amplitude > 0.0)
    return frequency[keep], amplitude[keep]


def plot_effort_spectrum(trace, path, window_start=None, title=''):
    """u(t) over the window and its amplitude spectrum, per joint (V; Hz, log axes)."""
    names = trace.joint_names
    mask = signals.window_mask(trace.time, window_start)
    figure, axes = _rows_figure(len(names), 2)
    for j, name in enumerate(names):
        frequency, amplitude, _, share = signals.effort_spectrum(trace, j, window_start)
        ax = axes[j, 0]
        ax.plot(*plots.envelope(trace.time[mask], trace.command[mask, j]), color='C2',
                linewidth=0.8)
        _label_joint(ax, name, 'u (V)')
        ax.set_xlabel('t (s)')
        ax = axes[j, 1]
        ax.plot(*_positive(frequency, amplitude), color='C2', linewidth=0.7)
        _spectrum_axes(ax, frequency[-1], share)
        ax.set_ylabel('amplitude (V)')
    figure.suptitle(title or 'Control effort and its amplitude spectrum')
    return plots.save(figure, path)


def _reversal_span(trace, joint, reversal, half_width):
    """(t - t_r, velocity, reference velocity, error) around a reversal, sign-normalised."""
    t = np.asarray(trace.time, float)
    mask = signals.window_mask(t, reversal - half_width, reversal + half_width)
    before = signals.window_mask(t, reversal - half_width, reversal)
    direction = np.sign(np.mean(trace.reference[before, 1, joint])) or 1.0
    error = trace.position[mask, joint] - trace.reference[mask, 0, joint]
    return (t[mask] - reversal, direction * trace.velocity[mask, joint],
            direction * trace.reference[mask, 1, joint], direction * error)


def _draw_reversal(axes_pair, span, color, label, reference=False):
    dt, velocity, reference_velocity, error = span
    if reference:
        axes_pair[0].plot(dt, reference_velocity, color='k', linestyle='--', linewidth=0.9,
                          label='reference yd_dot')
    axes_pair[0].plot(dt, velocity, color=color, linewidth=0.9, label=label)
    axes_pair[1].plot(dt, error, color=color, linewidth=0.9, label=label)


def _finish_reversal_axes(axes_pair, name, last):
    _label_joint(axes_pair[0], name, 'dq (rad/s)')
    _label_joint(axes_pair[1], '', 'e = x1 - yd (rad)')
    for ax in axes_pair:
        ax.axhline(0.0, color='0.8', linewidth=0.6)
        ax.axvline(0.0, color='0.6', linestyle=':', linewidth=0.8)
        if last:
            ax.set_xlabel('t - t_r (s)')


def plot_stick_slip(trace, path, window_start=None, title='', count=STACKED_REVERSALS):
    """Velocity and error around the first reference reversals in the window, stacked."""
    names = trace.joint_names
    figure, axes = _rows_figure(len(names), 2)
    for j, name in enumerate(names):
        found, half = signals.reference_reversals(trace, j, window_start, count=count)
        for r, reversal in enumerate(found):
            _draw_reversal(axes[j], _reversal_span(trace, j, reversal, half), f'C{r % 10}',
                           f't_r = {reversal:.3f} s', reference=r == 0)
        if not found.size:
            axes[j, 0].set_title('no reversal of the reference in the window',
                                 fontsize='small')
        _finish_reversal_axes(axes[j], name, j == len(names) - 1)
        if j == 0 and found.size:
            axes[j, 0].legend(loc='best', fontsize='x-small')
    figure.suptitle(title or 'Stick-slip at the reference velocity reversals '
                    '(sign-normalised: each drawn from + to - velocity)')
    return plots.save(figure, path)


def realism_figures(trace, window_start, name):
    """The report's realism figures: [(title, file name, draw(path))]."""
    figures = []
    if signals.measured_pairs(trace):
        figures += [
            ('Measured and true signals', 'measured_vs_true.png',
             lambda p: plot_measured(trace, p, window_start,
                                     f'Measured and true signals ({name})')),
            ('Measurement error', 'measurement_error.png',
             lambda p: plot_measured(trace, p, window_start,
                                     f'Measurement error, measured - true ({name})', True)),
        ]
    figures += [
        ('Control effort spectrum', 'effort_spectrum.png',
         lambda p: plot_effort_spectrum(trace, p, window_start,
                                        f'Control effort u and its spectrum ({name})')),
        ('Stick-slip at velocity reversals', 'stick_slip.png',
         lambda p: plot_stick_slip(trace, p, window_start,
                                   f'Stick-slip at the reference reversals ({name}; '
                                   'sign-normalised)')),
    ]
    return figures


def realism_markdown(trace, window_start):
    """The report's 'Realistic plant' section: list of Markdown lines."""
    lines = ['## Realistic plant', '']
    rms = signals.measurement_error_rms(trace, window_start)
    if rms:
        header = ['joint'] + [f'RMS {label} meas. - true ({unit})'
                              for label, (unit, _) in rms.items()]
        lines += ['Measurement error over the evaluation window:', '',
                  '| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
        for j, name in enumerate(trace.joint_names):
            lines.append('| ' + ' | '.join([name] + [f'{values[j]:.3g}' for _, values
                                                     in rms.values()]) + ' |')
        lines.append('')
    band = f'{signals.CHATTER_BAND_HZ:g}'
    lines += [f'Control effort over the evaluation window: share of the power of u about its '
              f'mean above {band} Hz (one-sided spectrum, Hann window), and at each of the '
              f'first {STACKED_REVERSALS} reversals of the reference velocity: time the true '
              'velocity stayed at rest (stiction), sign changes of the true velocity '
              '(1: a clean reversal; more: stick-slip back and forth), largest |e|:', '',
              f'| joint | u power above {band} Hz | largest peak above '
              f'{signals.PEAK_SEARCH_HZ:g} Hz | reversals t_r (s) | span (s) | at rest (ms) '
              '| dq sign changes | max abs e (rad) |',
              '|---|---|---|---|---|---|---|---|']
    for j, name in enumerate(trace.joint_names):
        frequency, amplitude, _, share = signals.effort_spectrum(trace, j, window_start)
        peak_f, peak_a = signals.spectral_peak(frequency, amplitude, signals.PEAK_SEARCH_HZ)
        found, half = signals.reference_reversals(trace, j, window_start,
                                                  count=STACKED_REVERSALS)
        stats = [signals.reversal_stats(trace, j, t_r, half) for t_r in found]
        lines.append(
            f'| {name} | {100 * share:.3g} % | {peak_a:.3g} V at {peak_f:.3g} Hz | '
            + (', '.join(f'{t_r:.3f}' for t_r in found) or '-') + f' | +-{half:.3g} | '
            + (', '.join(f'{1e3 * s["rest_s"]:.0f}' for s in stats) or '-') + ' | '
            + (', '.join(str(s['velocity_reversals']) for s in stats) or '-') + ' | '
            + (', '.join(f'{s["max_abs_error"]:.3g}' for s in stats) or '-') + ' |')
    return lines + ['']


# --- several runs --------------------------------------------------------------------------
def plot_stick_slip_overlay(traces, labels, joint_names, path, window_start=None, title=''):
    """Velocity and error of every run at the same reference reversal (the first in the
    window of the first run), per joint."""
    figure, axes = _rows_figure(len(joint_names), 2)
    for row, name in enumerate(joint_names):
        first = traces[0]
        j0 = first.joint_names.index(name)
        found, half = signals.reference_reversals(first, j0, window_start, count=1)
        if found.size:
            for r, (trace, label) in enumerate(zip(traces, labels)):
                span = _reversal_span(trace, trace.joint_names.index(name), found[0], half)
                _draw_reversal(axes[row], span, f'C{r % 10}', label, reference=r == 0)
            axes[row, 0].set_title(f't_r = {found[0]:.3f} s', fontsize='small')
            if row == 0:
                axes[row, 0].legend(loc='best', fontsize='x-small')
        else:
            axes[row, 0].set_title('no reversal of the reference in the window',
                                   fontsize='small')
        _finish_reversal_axes(axes[row], name, row == len(joint_names) - 1)
    figure.suptitle(title or 'Stick-slip at the same reversal (sign-normalised)')
    return plots.save(figure, path)


def plot_spectrum_overlay(traces, labels, joint_names, path, window_start=None, title=''):
    """The command's amplitude spectra of every run, per joint (log axes)."""
    figure, axes = _rows_figure(len(joint_names), 1, panel_width=9.0)
    for row, name in enumerate(joint_names):
        ax = axes[row, 0]
        for r, (trace, label) in enumerate(zip(traces, labels)):
            frequency, amplitude, _, share = signals.effort_spectrum(
                trace, trace.joint_names.index(name), window_start)
            ax.plot(*_positive(frequency, amplitude), color=f'C{r % 10}', linewidth=0.7,
                    label=f'{label}: {100 * share:.3g} % above '
                          f'{signals.CHATTER_BAND_HZ:g} Hz')
        _spectrum_axes(ax, frequency[-1])
        _label_joint(ax, name, 'amplitude of u (V)')
        ax.legend(loc='lower left', fontsize='x-small')
    figure.suptitle(title or 'Control effort spectra')
    return plots.save(figure, path)


def is_realistic(trace, document=None):
    """Whether a run's plant is not ideal: measured signals in its trace, or a ``realism``
    section in its metrics document."""
    return signals.has_measurements(trace) or bool((document or {}).get('realism'))
