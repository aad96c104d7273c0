#!/usr/bin/env python3
"""Tune the baselines of paper_sim honestly: PID + repetitive control, and ABSMC without NDO.

The procedure is documented in ``docs/pid_rc_tuning.md``; this script carries it out and
prints everything it tried. Stages:

``pid``
    Linear design of the PID gains from a stability-margin criterion, on the nominal model
    of the scenario's controller section, linearized at q0 = 0 and q0 = 1 rad (the range of
    y_d = sin t), discretized exactly with a zero-order hold at Ts, with the offline runner's
    timing (u_k from x_k, applied over [t_k, t_k+1]). Among the gains with a sensitivity
    peak Ms <= ``--ms-max`` at both points and a closed loop that stays stable with one extra
    sample of command delay, it takes the one with the smallest worst-case input-disturbance
    gain |G*S| at the reference frequency (max integral action, as Astrom and Hagglund's
    MIGO design). A coarse grid, then a finer one around the best.
``rc``
    Repetitive-control parameters for the chosen PID. Linear screening first: the learning
    converges when rho(w) = |Q*H*(1 - kr*z^m*Tv)| < 1 at every frequency, Tv being the
    loop's response from v to q (the PI path only: the derivative acts on the measured
    velocity, not on e + v) and H the linear interpolation of the fractional delay; only
    (kr, m, half width) with sup rho <= ``--rho-max`` at both linearization points are kept.
    Then offline runs of paper_sim (20 s) for the kept shapes and for learning start/ramp
    values; the best RMS error over the evaluation window wins.
``no_ndo``
    ABSMC without NDO: a sweep of the boundary width xi3 at Delta3 = 4500 A/s (> |D3| =
    4/L = 4000 A/s), with the sampled-loop limit xi3 > Delta3*Ts/(2 - k3*Ts) printed.

Usage::

    python scripts/tune_pid_rc.py                 # all stages, a few minutes
    python scripts/tune_pid_rc.py --stage pid     # linear design only, seconds
    python scripts/tune_pid_rc.py --stage rc --pid 6.5,560,0.5
"""

import argparse
import math
from pathlib import Path
import sys
import time

import numpy as np

_SRC = Path(__file__).resolve().parents[1] / 'ros2_ws' / 'src'
for _package in sorted(_SRC.glob('*/')):
    if str(_package) not in sys.path:
        sys.path.insert(0, str(_package))

from absmc_bringup.offline import run  # noqa: E402
from absmc_common import graph  # noqa: E402
from absmc_common.motor_model import MotorJointModel  # noqa: E402
from absmc_experiment.metrics import compute_metrics  # noqa: E402
from absmc_experiment.scenario import Scenario  # noqa: E402

LINEARIZATION_POINTS = (0.0, 1.0)  # q0 in rad
NO_NDO_MARGIN = 1.25  # xi3 over its sampled-loop limit
TIE = 0.02  # relative difference of window RMS errors below which candidates tie
FREQUENCIES = np.logspace(-1.0, math.log10(0.999 * math.pi / 1e-3), 3000)  # rad/s, Ts=1ms


# --------------------------------------------------------------------------- linear model

def expm(matrix):
    """Matrix exponential by scaling and squaring of a Taylor series (small matrices)."""
    norm = np.linalg.norm(matrix, 1)
    squarings = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0.0 else 0
    scaled = matrix / 2.0 ** squarings
    result = np.eye(len(matrix))
    term = np.eye(len(matrix))
    for k in range(1, 20):
        term = term @ scaled / k
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def discrete_plant(model, q0, ts):
    """ZOH discretization of eq. (1) linearized at q = q0 (rad), joint 0.

    Returns
    -------
    tuple of ndarray
        Ad (3, 3) and Bd (3,) of x = (q rad, dq rad/s, i A), u in V.
    """
    a, b, c, g = (float(v[0]) for v in (model.a, model.b, model.c, model.g))
    r_l, kb_l = float(model.r_over_l[0]), float(model.kb_over_l[0])
    continuous = np.array([[0.0, 1.0, 0.0],
                           [c * math.cos(q0), -b, a],
                           [0.0, -kb_l, -r_l]])
    augmented = np.zeros((4, 4))
    augmented[:3, :3] = continuous * ts
    augmented[:3, 3] = np.array([0.0, 0.0, g]) * ts
    exponential = expm(augmented)
    return exponential[:3, :3], exponential[:3, 3]


class LinearLoop:
    """Frequency responses of the sampled plant, u (V) to q (rad) and to dq (rad/s).

    Parameters
    ----------
    model : MotorJointModel
        Nominal model (joint 0 is used).
    q0 : float
        Linearization point in rad.
    ts : float
        Sample period in s.
    """

    def __init__(self, model, q0, ts):
        self.ts = ts
        self.ad, self.bd = discrete_plant(model, q0, ts)
        self.w = FREQUENCIES[FREQUENCIES < math.pi / ts]
        self.z = np.exp(1j * self.w * ts)
        responses = np.array([np.linalg.solve(z * np.eye(3) - self.ad, self.bd)
                              for z in self.z])
        self.gq, self.gv = responses[:, 0], responses[:, 1]
        self.integrator = ts * self.z / (self.z - 1.0)  # I_k = I_{k-1} + Ts*e_k

    def loop(self, kp, ki, kd):
        """Loop gain L broken at u, and Tv (v to q), for gains shaped (...,) -> (..., W)."""
        kp, ki, kd = (np.asarray(v, float)[..., None] for v in (kp, ki, kd))
        pi_part = (kp + ki * self.integrator) * self.gq
        loop = pi_part + kd * self.gv
        return loop, pi_part / (1.0 + loop)

    def disturbance_gain(self, kp, ki, kd, omega):
        """|G*S| in rad/V at omega (rad/s): error amplitude per volt of input disturbance."""
        z = np.exp(1j * omega * self.ts)
        gq, gv = np.linalg.solve(z * np.eye(3) - self.ad, self.bd)[:2]
        loop = (kp + ki * self.ts * z / (z - 1.0)) * gq + kd * gv
        return float(abs(gq / (1.0 + loop)))

    def spectral_radius(self, kp, ki, kd, delay=0):
        """Largest |eigenvalue| of the closed loop (r = 0), with `delay` extra samples."""
        n = 4 + delay
        row = np.zeros(n)
        row[:3] = (-(kp + ki * self.ts), -kd, 0.0)  # u_k = row @ (x_k, I_{k-1}, ...)
        row[3] = ki
        matrix = np.zeros((n, n))
        if delay == 0:
            matrix[:3, :] = np.outer(self.bd, row)
            matrix[:3, :3] += self.ad
        else:
            matrix[:3, :3] = self.ad
            matrix[:3, n - 1] = self.bd
            matrix[4, :] = row
            for j in range(1, delay):
                matrix[4 + j, 4 + j - 1] = 1.0
        matrix[3, 0] = -self.ts
        matrix[3, 3] += 1.0
        return float(np.abs(np.linalg.eigvals(matrix)).max())


def moving_average_response(half_width, w, ts):
    """Zero-phase response of the (2*half_width + 1)-tap moving average at w (rad/s)."""
    taps = 2 * half_width + 1
    x = w * ts / 2.0
    return np.sin(taps * x) / (taps * np.sin(x))


def interpolation_response(delay, z):
    """Linear interpolation at the fractional delay, relative to the exact delay."""
    frac = delay - math.floor(delay)
    return ((1.0 - frac) + frac / z) * z ** frac


def rc_factor(loop, tv, kr, lead, half_width, delay):
    """rho(w) = |Q*H*(1 - kr*z^m*Tv)|: error of period j+1 over period j, per frequency."""
    q = moving_average_response(half_width, loop.w, loop.ts)
    h = interpolation_response(delay, loop.z)
    return np.abs(q * h * (1.0 - kr * loop.z ** lead * tv))


# --------------------------------------------------------------------------- stages

def controller_setup(scenario):
    """Nominal model, Ts, reference frequency (rad/s) and period (s) of a scenario."""
    values = scenario.nodes[graph.NODE_CONTROLLER]
    model = MotorJointModel.from_parameters(values, 'model', 1)
    omega = scenario.nodes[graph.NODE_TRAJECTORY]['sine.omega'][0]
    return model, scenario.sample_period, omega, 2.0 * math.pi / omega


def pid_stage(scenario, ms_max, verbose=True):
    """Linear PID design; returns (kp, ki, kd)."""
    model, ts, omega, _ = controller_setup(scenario)
    loops = [LinearLoop(model, q0, ts) for q0 in LINEARIZATION_POINTS]

    def search(kps, kds, kis):
        found = []
        for kp in kps:
            for kd in kds:
                ms = np.max([np.abs(1.0 / (1.0 + lp.loop(kp, kis, kd)[0])).max(axis=-1)
                             for lp in loops], axis=0)
                for ki, peak in zip(kis, ms):
                    if peak > ms_max:
                        continue
                    radius = max(max(lp.spectral_radius(kp, ki, kd, delay) for delay in (0, 1))
                                 for lp in loops)
                    if radius >= 1.0:
                        continue
                    gain = max(lp.disturbance_gain(kp, ki, kd, omega) for lp in loops)
                    found.append((gain, kp, ki, kd, peak, radius))
        found.sort()
        return found

    start = time.time()
    coarse = search(np.logspace(0.0, 1.6, 17), np.logspace(-1.5, 0.5, 21),
                    np.logspace(1.0, 3.5, 26))
    if not coarse:
        raise SystemExit(f'tune_pid_rc: no PID gains reach Ms <= {ms_max}')
    _, kp0, ki0, kd0, _, _ = coarse[0]
    fine = search(kp0 * np.linspace(0.7, 1.3, 13), kd0 * np.linspace(0.7, 1.3, 13),
                  ki0 * np.linspace(0.7, 1.3, 25))
    best = fine[0] if fine and fine[0][0] < coarse[0][0] else coarse[0]
    # Three significant digits, if that still meets the criterion.
    rounded = tuple(float(f'{v:.3g}') for v in best[1:4])
    check = search([rounded[0]], [rounded[2]], np.array([rounded[1]]))
    if check:
        best = check[0]
    if verbose:
        print(f'[pid] Ms <= {ms_max} at q0 = {LINEARIZATION_POINTS} rad, stable with +1 sample '
              f'delay; {len(coarse)} coarse and {len(fine)} fine admissible gains '
              f'({time.time() - start:.1f} s)')
        print(f'[pid] best 8 by worst-case |G*S|(j{omega:g}) (error per volt of input '
              'disturbance):')
        print('[pid]   |GS| rad/V      kp V/rad   ki V/(rad s)  kd V s/rad   Ms     rho_cl')
        for gain, kp, ki, kd, peak, radius in fine[:8]:
            print(f'[pid]   {gain:.3e}   {kp:9.3f}  {ki:11.2f}  {kd:10.4f}  {peak:5.3f}  '
                  f'{radius:.5f}')
        gain, kp, ki, kd, peak, _ = best
        lp = loops[0]
        loop, _ = lp.loop(kp, ki, kd)
        cross = np.where(np.diff(np.sign(np.abs(loop) - 1.0)))[0]
        margins = ', '.join(f'w_c {lp.w[i]:.1f} rad/s PM {180 + np.angle(loop[i], True):.1f} deg'
                            for i in cross)
        print(f'[pid] chosen kp {kp:.3f} ki {ki:.2f} kd {kd:.4f}: Ms {peak:.3f}, {margins}; '
              f'expected PID-only error {4.0 * gain:.2e} rad for a 4 V input disturbance')
    return float(best[1]), float(best[2]), float(best[3])


def rc_screen(scenario, pid, rho_max, verbose=True):
    """Linear RC screening; returns [(kr, m, half_width, sup_rho, rho_fundamental)]."""
    model, ts, omega, period = controller_setup(scenario)
    delay = period / ts
    loops = [LinearLoop(model, q0, ts) for q0 in LINEARIZATION_POINTS]
    tvs = [lp.loop(*pid)[1] for lp in loops]
    index = [int(np.argmin(np.abs(lp.w - omega))) for lp in loops]
    kept = []
    for kr in (0.5, 0.75, 1.0, 1.25):
        for half_width in (10, 20, 40, 60, 80, 100, 150):
            admissible = []
            for lead in range(0, 81, 2):
                rhos = [rc_factor(lp, tv, kr, lead, half_width, delay)
                        for lp, tv in zip(loops, tvs)]
                sup = max(float(r.max()) for r in rhos)
                fundamental = max(float(r[i]) for r, i in zip(rhos, index))
                if sup <= rho_max:
                    admissible.append((fundamental, sup, lead))
            if not admissible:
                if verbose:
                    print(f'[rc]  kr {kr:4.2f} half width {half_width:3d}: no lead m in 0..80 '
                          f'gives sup rho <= {rho_max} (refused)')
                continue
            fundamental, sup, lead = min(admissible)
            leads = [item[2] for item in admissible]
            if verbose:
                print(f'[rc]  kr {kr:4.2f} half width {half_width:3d}: sup rho <= {rho_max} for '
                      f'm in {min(leads)}..{max(leads)}; fastest at w0: m {lead:2d}, rho(w0) '
                      f'{fundamental:.3f}, sup rho {sup:.3f} (kept)')
            kept.append((kr, lead, half_width, sup, fundamental))
    return kept


def simulate(scenario, controller, overrides):
    """One offline run; returns metrics over the window and per reference period."""
    values = {f'{controller}.{key}': value for key, value in overrides.items()}
    varied = scenario.with_overrides({graph.NODE_CONTROLLER: values})
    trace = run(varied, controller)
    window = varied.experiment['evaluation_start']
    metrics = compute_metrics(trace, window)['per_joint'][trace.joint_names[0]]
    t = trace.time
    error = trace.position[:, 0] - trace.reference[:, 0, 0]
    _, _, _, period = controller_setup(scenario)
    periods = []
    for j in range(int(t[-1] // period)):
        mask = (t >= j * period) & (t < (j + 1) * period)
        periods.append(float(np.sqrt(np.mean(error[mask] ** 2))))
    metrics['period_rms'] = periods
    metrics['peak_abs_u'] = float(np.abs(trace.command).max())
    return metrics


def describe(metrics):
    periods = ' '.join(f'{p:.2e}' for p in metrics['period_rms'])
    return (f'RMS e {metrics["rms_error"]:.3e}  max|e| {metrics["max_error"]:.3e}  '
            f'TV(u)/s {metrics["tv_u_per_s"]:.3g}  max|u| {metrics["max_abs_u"]:.2f} '
            f'(run {metrics["peak_abs_u"]:.2f})  period RMS {periods}')


def rc_stage(scenario, pid, rho_max):
    """RC screening and offline sweep; returns the chosen pid_rc overrides."""
    kp, ki, kd = pid
    print(f'[rc] PID kp {kp:.3f} ki {ki:.2f} kd {kd:.4f}; screening (kr, m, Q half width) '
          f'by sup rho <= {rho_max}')
    kept = rc_screen(scenario, pid, rho_max)
    if not kept:
        raise SystemExit('tune_pid_rc: no repetitive shape converges for these PID gains')
    base = {'kp': [kp], 'ki': [ki], 'kd': [kd]}
    reference = simulate(scenario, 'pid_rc', dict(base, learning_gain=0.0))
    print(f'[rc] plain PID (kr = 0):                     {describe(reference)}')
    results = []
    for kr, lead, half_width, sup, _ in kept:
        shape = dict(base, learning_gain=kr, phase_lead=lead, filter_half_width=half_width,
                     learning_start=1.0, learning_ramp=1.0)
        metrics = simulate(scenario, 'pid_rc', shape)
        results.append((metrics, shape))
        print(f'[rc] kr {kr:4.2f} m {lead:2d} w {half_width:3d} (sup rho {sup:.2f}), start 1 s '
              f'ramp 1 s: {describe(metrics)}', flush=True)
    best_shape = select(results)[1]
    for start in (0.25, 0.5, 1.0, 2.0):
        for ramp in (0.0, 0.5, 1.0, 2.0):
            if start == 1.0 and ramp == 1.0:
                continue
            candidate = dict(best_shape, learning_start=start, learning_ramp=ramp)
            metrics = simulate(scenario, 'pid_rc', candidate)
            results.append((metrics, candidate))
            print(f'[rc] best shape, start {start:4.2f} s ramp {ramp:3.1f} s: '
                  f'{describe(metrics)}', flush=True)
    metrics, chosen = select(results)
    print(f'[rc] chosen (window RMS within {TIE:.0%} of the best, then the smallest RMS of the '
          f'last whole period): {chosen}')
    print(f'[rc] chosen: {describe(metrics)}')
    return chosen


def select(results):
    """Best (metrics, overrides): RMS e over the window, near-ties by the last period's RMS.

    The window RMS is dominated by the start of the window, before the repetitive signal
    acts, and hardly depends on the repetitive parameters; within TIE of the best it is
    a tie, broken by the steady error the learning reaches (the last whole period).
    """
    best = min(metrics['rms_error'] for metrics, _ in results)
    ties = [item for item in results if item[0]['rms_error'] <= (1.0 + TIE) * best]
    return min(ties, key=lambda item: item[0]['period_rms'][-1])


def no_ndo_stage(scenario, delta3=4500.0):
    """Boundary-width sweep of ABSMC without NDO."""
    values = scenario.nodes[graph.NODE_CONTROLLER]
    k3 = values['absmc_no_ndo.k3'][0]
    ts = scenario.sample_period
    limit = delta3 * ts / (2.0 - k3 * ts)
    monotone = delta3 * ts / (1.0 - k3 * ts)
    print(f'[no_ndo] Delta3 {delta3:g} A/s; inside the boundary layer the switching term is a '
          f'linear gain Delta3/xi3 on s3; sampled at Ts it oscillates for xi3 < '
          f'{monotone:.2f} A and diverges into chattering for xi3 < {limit:.2f} A')
    reference = simulate(scenario, 'smc_sign', {'delta3': [delta3]})
    print(f'[no_ndo] smc_sign reference:   {describe(reference)}')
    chosen = round(NO_NDO_MARGIN * limit, 1)
    for xi3 in sorted({0.05, 0.5, 1.0, 2.0, 2.5, chosen, 4.0, round(monotone, 2)}):
        metrics = simulate(scenario, 'absmc_no_ndo', {'delta3': [delta3], 'xi3': [xi3]})
        print(f'[no_ndo] xi3 {xi3:5.2f} A: {describe(metrics)}', flush=True)
    print(f'[no_ndo] chosen xi3 = {NO_NDO_MARGIN:g} x {limit:.2f} A = {chosen} A: the '
          'smallest boundary layer (smallest error) with a margin on the sampled-loop limit')
    return chosen


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--scenario', default='paper_sim')
    parser.add_argument('--stage', choices=('all', 'pid', 'rc', 'no_ndo'), default='all')
    parser.add_argument('--ms-max', type=float, default=2.0,
                        help='sensitivity peak bound of the PID loop (default 2.0)')
    parser.add_argument('--rho-max', type=float, default=0.9,
                        help='bound on the RC convergence factor at every frequency')
    parser.add_argument('--pid', help='kp,ki,kd for the rc stage (default: the pid stage)')
    args = parser.parse_args(argv)
    scenario = Scenario.load(args.scenario)
    if args.stage in ('all', 'pid') or (args.stage == 'rc' and not args.pid):
        pid = pid_stage(scenario, args.ms_max)
    if args.pid:
        pid = tuple(float(v) for v in args.pid.split(','))
    if args.stage in ('all', 'rc'):
        chosen = rc_stage(scenario, pid, args.rho_max)
        chosen = dict(chosen, period=controller_setup(scenario)[3])
        fields = ', '.join(f'{key}: {value}' for key, value in chosen.items())
        print(f'[rc] scenario block:\n    pid_rc: {{{fields}}}')
    if args.stage in ('all', 'no_ndo'):
        no_ndo_stage(scenario)
    return 0


if __name__ == '__main__':
    sys.exit(main())
