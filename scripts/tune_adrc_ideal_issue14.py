#!/usr/bin/env python3
"""Tune ADRC for the ideal paper_sim plant by the PID's criterion (issue 14).

docs/pid_rc_tuning.md, "Super-twisting SMC and ADRC on the ideal plant". The criterion and
the grid budget of ``scripts/tune_pid_rc.py --stage pid``, applied to the bandwidths
(wc, wo, wi) of ``absmc_controller.adrc.Adrc``: on the nominal joint model linearized at
q0 = 0 and 1 rad and discretized exactly (ZOH, the offline runner's timing), among the
gains with Ms <= ``--ms-max`` at both points and a closed loop stable with 0 and 1 extra
sample of command delay, the one with the smallest worst-case |G*S|(j w0) (error per volt
of input disturbance at the reference frequency). A coarse log grid of 17 x 21 x 26, then a
0.7-1.3 grid of 13 x 13 x 25 around the best, rounded to 3 digits.

ADRC is linear (the current limit off; it binds only in the start transient): its
discrete state-space (ESO z1..z3, current integral; from (q, dq, i) to u) is taken from the
controller class itself by finite differences, exact for an affine map. ``--check-pid``
runs the same analysis on PidRepetitive and prints its Ms and |G*S| beside
tune_pid_rc.LinearLoop's, to check the loop algebra.

``--dual-arm --scenario exp1_circle``: the dual arm's envelope instead (docs/experiments.md,
"Gains and how they were tuned", that of ABSMC + NDO and the PID there): per joint on its
nominal model, Ms <= 2, stable with 0 and 1 extra sample of delay for a true inertia of
0.5 to 2 times the nominal, the least |q/d2|(j 2 pi/5); a grid of 960 candidates (10 wc x
12 wo x 8 wi), ranked per motor group and over every joint.

Usage::

    python scripts/tune_adrc_ideal_issue14.py              # a few minutes
    python scripts/tune_adrc_ideal_issue14.py --gains 50,300,500   # one candidate's figures
    python scripts/tune_adrc_ideal_issue14.py --dual-arm --scenario exp1_circle
"""

import argparse
import math
from pathlib import Path
import sys
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tune_pid_rc as base  # noqa: E402

from absmc_common import graph  # noqa: E402
from absmc_common.motor_model import MotorJointModel  # noqa: E402
from absmc_controller.adrc import Adrc  # noqa: E402
from absmc_controller.pid_repetitive import PidRepetitive  # noqa: E402
from absmc_experiment.scenario import Scenario  # noqa: E402


def adrc_state_space(model, ts, wc, wo, wi, b0=0.0):
    """(Ac, Bc, Cc, Dc) of ADRC at zero reference: xc' = Ac xc + Bc x, u = Cc xc + Dc x.

    xc = (z1, z2, z3, current integral), x = (q rad, dq rad/s, i A), u in V; b0 is the
    ESO's input gain (0: the model's).
    """
    def step(xc, x):
        controller = Adrc(model, [wc], [wo], [wi], [b0], ts)
        controller.eso.reset([0.0])
        controller.eso.z[:, 0] = xc[:3]
        controller._current_integral[0] = xc[3]
        u = controller.step(np.array([x[0]]), np.array([x[1]]), np.array([x[2]]),
                            np.zeros((4, 1)), None)
        new = np.concatenate((controller.eso.z[:, 0], controller._current_integral))
        return new, float(u[0])
    return _affine(step, 4)


def pid_state_space(model, ts, kp, ki, kd):
    """(Ac, Bc, Cc, Dc) of the plain PID (no RC) at zero reference; xc = the integral."""
    def step(xc, x):
        controller = PidRepetitive(np.array([kp]), np.array([ki]), np.array([kd]), ts)
        controller._integral[0] = xc[0]
        u = controller.step(np.array([x[0]]), np.array([x[1]]), np.array([x[2]]),
                            np.zeros((4, 1)), None)
        return np.array([controller._integral[0]]), float(u[0])
    return _affine(step, 1)


def _affine(step, nc):
    zero_c, zero_x = np.zeros(nc), np.zeros(3)
    base_state, base_u = step(zero_c, zero_x)
    ac, cc = np.zeros((nc, nc)), np.zeros(nc)
    bc, dc = np.zeros((nc, 3)), np.zeros(3)
    for j in range(nc):
        unit = np.zeros(nc)
        unit[j] = 1.0
        new, u = step(unit, zero_x)
        ac[:, j], cc[j] = new - base_state, u - base_u
    for j in range(3):
        unit = np.zeros(3)
        unit[j] = 1.0
        new, u = step(zero_c, unit)
        bc[:, j], dc[j] = new - base_state, u - base_u
    return ac, bc, cc, dc


class Loop:
    """The sampled plant at q0 with a linear controller (Ac, Bc, Cc, Dc), broken at u."""

    def __init__(self, model, q0, ts):
        self.ts = ts
        self.ad, self.bd = base.discrete_plant(model, q0, ts)
        self.w = base.FREQUENCIES[base.FREQUENCIES < math.pi / ts]
        self.z = np.exp(1j * self.w * ts)
        self.g = np.array([np.linalg.solve(z * np.eye(3) - self.ad, self.bd) for z in self.z])
        # ZOH input vector of an acceleration disturbance d2 (enters dq' like a*i)
        augmented = np.zeros((4, 4))
        a, b, c = (float(v[0]) for v in (model.a, model.b, model.c))
        continuous = np.array([[0.0, 1.0, 0.0], [c * math.cos(q0), -b, a],
                               [0.0, -float(model.kb_over_l[0]), -float(model.r_over_l[0])]])
        augmented[:3, :3], augmented[1, 3] = continuous * ts, ts
        self.bd2 = base.expm(augmented)[:3, 3]

    def figures(self, controller, omega):
        """(Ms, |G*S|(j omega) rad/V, spectral radius with 0 and 1 extra delay sample)."""
        ac, bc, cc, dc = controller
        nc = len(ac)
        eye = np.eye(nc)
        zs = np.append(self.z, np.exp(1j * omega * self.ts))
        gs = np.vstack((self.g, np.linalg.solve(zs[-1] * np.eye(3) - self.ad, self.bd)))
        # K(z) (3,) per z: Cc (zI - Ac)^-1 Bc + Dc
        k = np.einsum('c,zcx->zx', cc, np.linalg.solve(zs[:, None, None] * eye - ac, bc)) + dc
        loop = -np.einsum('zx,zx->z', k, gs)
        sensitivity = 1.0 / (1.0 + loop)
        ms = float(np.abs(sensitivity[:-1]).max())
        gain = float(abs(gs[-1, 0] * sensitivity[-1]))
        return ms, gain, self.radius(controller)

    def radius(self, controller):
        """Largest closed-loop |eigenvalue| over 0 and 1 extra sample of command delay."""
        ac, bc, cc, dc = controller
        nc = len(ac)
        closed = np.block([[self.ad + np.outer(self.bd, dc), np.outer(self.bd, cc)],
                           [bc, ac]])
        delayed = np.zeros((4 + nc, 4 + nc))
        delayed[:3, :3], delayed[:3, -1] = self.ad, self.bd
        delayed[3:3 + nc, :3], delayed[3:3 + nc, 3:3 + nc] = bc, ac
        delayed[-1, :3], delayed[-1, 3:3 + nc] = dc, cc
        return max(float(np.abs(np.linalg.eigvals(m)).max()) for m in (closed, delayed))

    def acceleration_gain(self, controller, omega):
        """|q/d2|(j omega), rad per rad/s^2: d2 enters q'' (torque disturbance over Mt)."""
        ac, bc, cc, dc = controller
        z = np.exp(1j * omega * self.ts)
        k = cc @ np.linalg.solve(z * np.eye(len(ac)) - ac, bc) + dc
        x = np.linalg.solve(z * np.eye(3) - self.ad - np.outer(self.bd, k), self.bd2)
        return float(abs(x[0]))


def search(loops, model, ts, omega, ms_max, wcs, wos, wis):
    found = []
    for wc in wcs:
        for wo in wos:
            for wi in wis:
                if wo * ts >= 2.0 or wi * ts >= 2.0:
                    continue
                controller = adrc_state_space(model, ts, wc, wo, wi)
                figures = [lp.figures(controller, omega) for lp in loops]
                ms = max(f[0] for f in figures)
                radius = max(f[2] for f in figures)
                if ms > ms_max or radius >= 1.0:
                    continue
                found.append((max(f[1] for f in figures), wc, wo, wi, ms, radius))
    found.sort()
    return found


GROUPS = {'large': (0, 1), 'medium': (2, 3, 4), 'small': (5, 6)}  # joints of one arm
INERTIA_SCALES = (0.5, 0.625, 0.75, 0.875, 1.0, 1.25, 1.5, 1.75, 2.0)


def joint_model(values, joint, scale=1.0):
    """The nominal model of one joint of a multi-joint controller section, Mt scaled."""
    physical = {key: [float(np.asarray(values[f'model.{key}'])[joint])] for key in
                ('Kt', 'Mt', 'B', 'N', 'R', 'Kb', 'L', 'gear_ratio')}
    physical['Mt'] = [physical['Mt'][0] * scale]
    return MotorJointModel.from_physical(**physical)


def dual_arm(scenario, ms_max):
    """The dual arm's envelope (docs/experiments.md, "Gains and how they were tuned").

    Per joint on its nominal model (N = 0): Ms <= ms_max, stable with 0 and 1 extra sample
    of delay for a true inertia 0.5..2 x nominal, then the least |q/d2|(j w0), w0 = 2 pi / 5
    rad/s; per motor group the candidate with the smallest worst |q/d2| over the group, and
    the candidate with the smallest worst over every joint.
    """
    values = scenario.nodes[graph.NODE_CONTROLLER]
    ts, omega = scenario.sample_period, 2.0 * math.pi / 5.0
    joints = [j for group in GROUPS.values() for j in group]
    nominal = {j: Loop(joint_model(values, j), 0.0, ts) for j in joints}
    scaled = {j: [Loop(joint_model(values, j, s), 0.0, ts) for s in INERTIA_SCALES]
              for j in joints}
    start = time.time()
    table = []
    for wc in np.logspace(1.0, 2.6, 10):
        for wo in np.logspace(1.3, 3.28, 12):
            for wi in np.logspace(1.7, 3.28, 8):
                gains = {}
                for j in joints:
                    controller = adrc_state_space(joint_model(values, j), ts, wc, wo, wi)
                    ms = nominal[j].figures(controller, omega)[0]
                    if ms > ms_max or max(lp.radius(controller) for lp in scaled[j]) >= 1.0:
                        gains[j] = math.inf
                        continue
                    gains[j] = nominal[j].acceleration_gain(controller, omega)
                table.append(((wc, wo, wi), gains))
    print(f'[dual_arm] {len(table)} candidates, Ms <= {ms_max}, stable for 0.5..2 x inertia '
          f'with +0/+1 sample delay ({time.time() - start:.0f} s)')
    for name, group in list(GROUPS.items()) + [('every joint', tuple(joints))]:
        ranked = sorted(table, key=lambda row: max(row[1][j] for j in group))
        admissible = sum(1 for row in ranked if max(row[1][j] for j in group) < math.inf)
        print(f'[dual_arm] {name} (joints {[j + 1 for j in group]}): {admissible} meet the '
              'envelope; best by worst |q/d2|(j w0) rad per rad/s^2:')
        for (wc, wo, wi), gains in ranked[:4]:
            print(f'[dual_arm]   wc {wc:7.2f} wo {wo:7.2f} wi {wi:7.2f}: '
                  f'{max(gains[j] for j in group):.3e}')
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--scenario', default='paper_sim')
    parser.add_argument('--ms-max', type=float, default=2.0)
    parser.add_argument('--gains', help='wc,wo,wi: print this candidate only')
    parser.add_argument('--check-pid', action='store_true')
    parser.add_argument('--dual-arm', action='store_true',
                        help="the dual arm's envelope per motor group (--scenario exp1_circle)")
    args = parser.parse_args(argv)
    if args.dual_arm:
        return dual_arm(Scenario.load(args.scenario), args.ms_max)
    model, ts, omega, _ = base.controller_setup(Scenario.load(args.scenario))
    loops = [Loop(model, q0, ts) for q0 in base.LINEARIZATION_POINTS]
    if args.check_pid:
        for q0, lp in zip(base.LINEARIZATION_POINTS, loops):
            reference = base.LinearLoop(model, q0, ts)
            ms_ref = float(np.abs(1.0 / (1.0 + reference.loop(7.15, 626.0, 0.498)[0])).max())
            ms, gain, radius = lp.figures(pid_state_space(model, ts, 7.15, 626.0, 0.498), omega)
            print(f'[check] q0 {q0}: PID (7.15, 626, 0.498) Ms {ms:.4f} (LinearLoop '
                  f'{ms_ref:.4f}), |GS| {gain:.4e} (LinearLoop '
                  f'{reference.disturbance_gain(7.15, 626.0, 0.498, omega):.4e}), '
                  f'rho {radius:.5f}')
    if args.gains:
        wc, wo, wi = (float(v) for v in args.gains.split(','))
        for q0, lp in zip(base.LINEARIZATION_POINTS, loops):
            ms, gain, radius = lp.figures(adrc_state_space(model, ts, wc, wo, wi), omega)
            print(f'[adrc] ({wc:g}, {wo:g}, {wi:g}) q0 {q0}: Ms {ms:.3f}, |GS|(j{omega:g}) '
                  f'{gain:.3e} rad/V, rho {radius:.5f}')
        return 0
    start = time.time()
    coarse = search(loops, model, ts, omega, args.ms_max, np.logspace(0.7, 2.6, 17),
                    np.logspace(1.3, 3.28, 21), np.logspace(1.7, 3.28, 26))
    if not coarse:
        raise SystemExit(f'tune_adrc_ideal_issue14: no ADRC gains reach Ms <= {args.ms_max}')
    _, wc0, wo0, wi0, _, _ = coarse[0]
    fine = search(loops, model, ts, omega, args.ms_max, wc0 * np.linspace(0.7, 1.3, 13),
                  wo0 * np.linspace(0.7, 1.3, 13), wi0 * np.linspace(0.7, 1.3, 25))
    best = fine[0] if fine and fine[0][0] < coarse[0][0] else coarse[0]
    rounded = tuple(float(f'{v:.3g}') for v in best[1:4])
    check = search(loops, model, ts, omega, args.ms_max, *([v] for v in rounded))
    if check:
        best = check[0]
    print(f'[adrc] Ms <= {args.ms_max} at q0 = {base.LINEARIZATION_POINTS} rad, stable with '
          f'+0 and +1 sample delay; {len(coarse)} coarse and {len(fine)} fine admissible '
          f'({time.time() - start:.0f} s)')
    print('[adrc]   |GS| rad/V   wc rad/s   wo rad/s   wi 1/s     Ms     rho_cl')
    for gain, wc, wo, wi, ms, radius in (coarse[:4] + fine[:8]):
        print(f'[adrc]   {gain:.3e}  {wc:8.2f}  {wo:9.2f}  {wi:8.2f}  {ms:5.3f}  {radius:.5f}')
    gain, wc, wo, wi, ms, radius = best
    print(f'[adrc] chosen wc {wc:g} wo {wo:g} wi {wi:g}: Ms {ms:.3f}, |GS| {gain:.3e} rad/V, '
          f'expected error {4.0 * gain:.2e} rad for a 4 V input disturbance')
    return 0


if __name__ == '__main__':
    sys.exit(main())
