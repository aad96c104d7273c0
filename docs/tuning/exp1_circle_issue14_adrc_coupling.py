#!/usr/bin/env python3
"""ADRC's delay margin on the ideal dual arm against the inertia its envelope assumed.

docs/experiments.md, "Delay margins (ideal dual arm)". The dual-arm envelope
(scripts/tune_adrc_ideal_issue14.py --dual-arm) checks each joint's loop alone, a true
inertia of 0.5 to 2 times the nominal Mt_j = (M + A)_jj at the ready posture. With the
other joints free to move, joint j's current accelerates it by n Kt [(M + A)^-1]_jj per A,
which is the input gain of a single joint of inertia 1 / [(M + A)^-1]_jj <= (M + A)_jj.
This prints, per joint of one arm (the arms are mirrored): (M + A)_jj / Mt and that
effective inertia over Mt (at the ready posture, or along a run's joint positions with
``--trace``), and the inertia scales (around 1) for which the joint's loop alone, under
exp1_circle's ADRC gains, is stable with 0, 1 and 2 extra samples of command delay. Then
one arm linearized at ready with every joint under its ADRC (the seven loops coupled through
M + A): the closed loop's spectral radius, with the ESOs' b0 the nominal a = n Kt / Mt and
with b0 = n Kt [(M + A)^-1]_jj (``--b0`` prints those for ``absmc_controller.adrc.b0``).

Usage (after ``source scripts/env.sh``)::

    python docs/tuning/exp1_circle_issue14_adrc_coupling.py [--trace DIR/trace.npz] [--b0]
"""

import argparse
import math
from pathlib import Path
import sys

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / 'scripts'))
import tune_adrc_ideal_issue14 as adrc_tuning  # noqa: E402
import tune_pid_rc as base  # noqa: E402

from absmc_common import graph  # noqa: E402
from absmc_experiment.scenario import Scenario  # noqa: E402
from arm_sim.rigid_body import GRAVITY, RigidBodyModel  # noqa: E402
from dual_arm_description import robot_model  # noqa: E402

# exp1_circle's ADRC gains (docs/tuning/eval_exp1_circle_issue14.yaml), joints of one arm
WC = (264.38, 264.38, 264.38, 264.38, 264.38, 175.57, 175.57)
WO, WI = 69.18, 673.86
SCALES = np.round(np.arange(0.10, 2.501, 0.01), 2)


def radius(model, ts, controller, delay):
    """Closed-loop spectral radius of one joint with ``delay`` extra command samples."""
    ad, bd = base.discrete_plant(model, 0.0, ts)
    ac, bc, cc, dc = controller
    nc = len(ac)
    size = 3 + nc + delay
    closed = np.zeros((size, size))
    closed[:3, :3] = ad
    closed[3:3 + nc, :3], closed[3:3 + nc, 3:3 + nc] = bc, ac
    if delay == 0:
        closed[:3, :3] += np.outer(bd, dc)
        closed[:3, 3:3 + nc] = np.outer(bd, cc)
    else:
        # delay line u(k - delay) ... u(k - 1); the plant takes the oldest
        closed[:3, -1] = bd
        closed[3 + nc, :3], closed[3 + nc, 3:3 + nc] = dc, cc
        for m in range(1, delay):
            closed[3 + nc + m, 3 + nc + m - 1] = 1.0
    return float(np.abs(np.linalg.eigvals(closed)).max())


def stable_scales(values, joint, ts, delay):
    """(least, largest) inertia scale of SCALES around 1 with the loop stable (nan: none)."""
    controller = adrc_tuning.adrc_state_space(adrc_tuning.joint_model(values, joint), ts,
                                              WC[joint], WO, WI)
    stable = [radius(adrc_tuning.joint_model(values, joint, s), ts, controller, delay) < 1.0
              for s in SCALES]
    one = int(np.argmin(abs(SCALES - 1.0)))
    if not stable[one]:
        return math.nan, math.nan
    low = high = one
    while low > 0 and stable[low - 1]:
        low -= 1
    while high < len(SCALES) - 1 and stable[high + 1]:
        high += 1
    return float(SCALES[low]), float(SCALES[high])


def coupled_radius(values, ts, inertia, stiffness, delay, b0=None):
    """Spectral radius of one arm (7 joints) under per-joint ADRC, linearized at a posture.

    inertia: (M + A) (7, 7) kg m^2; stiffness: dG/dq (7, 7) N m/rad (zeros: no gravity);
    the plant x = (q, dq, i) with (M + A) q'' = n Kt i - B dq - stiffness q, ZOH at ts;
    ``delay`` extra samples on every command; b0 (7,) the ESOs' input gains (None: a).
    """
    n = 7
    kt = np.asarray(values['model.Kt'], float)[:n] * np.asarray(
        values['model.gear_ratio'], float)[:n]
    viscous = np.asarray(values['model.B'], float)[:n]
    r_l = np.asarray(values['model.R'], float)[:n] / np.asarray(values['model.L'], float)[:n]
    kb_l = np.asarray(values['model.Kb'], float)[:n] / np.asarray(values['model.L'], float)[:n]
    inverse = np.linalg.inv(inertia)
    continuous = np.zeros((3 * n, 4 * n))
    continuous[:n, n:2 * n] = np.eye(n)
    continuous[n:2 * n, :n] = -inverse @ stiffness
    continuous[n:2 * n, n:2 * n] = -inverse * viscous
    continuous[n:2 * n, 2 * n:3 * n] = inverse * kt
    continuous[2 * n:3 * n, n:2 * n] = -np.diag(kb_l)
    continuous[2 * n:3 * n, 2 * n:3 * n] = -np.diag(r_l)
    continuous[2 * n:3 * n, 3 * n:] = np.diag(
        1.0 / np.asarray(values['model.L'], float)[:n])
    augmented = np.zeros((4 * n, 4 * n))
    augmented[:3 * n] = continuous * ts
    exponential = base.expm(augmented)
    ad, bd = exponential[:3 * n, :3 * n], exponential[:3 * n, 3 * n:]
    nc = 4
    size = 3 * n + nc * n + delay * n
    closed = np.zeros((size, size))
    closed[:3 * n, :3 * n] = ad
    for j in range(n):
        ac, bc, cc, dc = adrc_tuning.adrc_state_space(
            adrc_tuning.joint_model(values, j), ts, WC[j], WO, WI, 0.0 if b0 is None else b0[j])
        rows = slice(3 * n + nc * j, 3 * n + nc * (j + 1))
        plant = [j, n + j, 2 * n + j]
        closed[rows, plant], closed[rows, rows] = bc, ac
        if delay == 0:
            closed[:3 * n, plant] += np.outer(bd[:, j], dc)
            closed[:3 * n, rows] += np.outer(bd[:, j], cc)
        else:
            line = [3 * n + nc * n + m * n + j for m in range(delay)]
            closed[line[0], plant], closed[line[0], rows] = dc, cc
            for m in range(1, delay):
                closed[line[m], line[m - 1]] = 1.0
            closed[:3 * n, line[-1]] = bd[:, j]
    return float(np.abs(np.linalg.eigvals(closed)).max())


def gravity_stiffness(rigid, q, step=1e-6):
    """dG/dq of the left arm (7, 7) in N m/rad by central differences."""
    columns = []
    for j in range(7):
        dq = np.zeros(len(q))
        dq[j] = step
        zero = np.zeros(len(q))
        columns.append((rigid.bias((), q + dq, zero) - rigid.bias((), q - dq, zero))[:7]
                       / (2.0 * step))
    return np.array(columns).T


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--trace', help='a run of exp1_circle: the effective inertia along '
                        'its joint positions')
    parser.add_argument('--b0', action='store_true', help='print b0 at the ready posture')
    args = parser.parse_args(argv)
    scenario = Scenario.load('exp1_circle')
    values = scenario.nodes[graph.NODE_CONTROLLER]
    ts = scenario.sample_period
    mt = np.asarray(values['model.Mt'], float)
    torque_per_amp = (np.asarray(values['model.Kt'], float)
                      * np.asarray(values['model.gear_ratio'], float))
    armature = robot_model.motor_table()['armature']
    rigid = RigidBodyModel(str(robot_model.default_urdf_path()), GRAVITY)
    try:
        ready = np.asarray(robot_model.posture('ready'), float)
        postures = ready[None] if args.trace is None else np.load(args.trace)['position']
        ratios, diagonal = [], []
        for q in postures[::max(1, len(postures) // 400)]:
            inertia = rigid.mass_matrix((), np.asarray(q, float)) + np.diag(armature)
            ratios.append(1.0 / np.diag(np.linalg.inv(inertia)) / mt)
            diagonal.append(np.diag(inertia) / mt)
        ready_inertia = (rigid.mass_matrix((), ready) + np.diag(armature))[:7, :7]
        ready_inverse = np.linalg.inv(ready_inertia)
        stiffness = gravity_stiffness(rigid, ready)
    finally:
        rigid.close()
    ratios, diagonal = np.array(ratios), np.array(diagonal)
    print('joint, over the postures: (M+A)_jj / Mt min max, 1 / [(M+A)^-1]_jj / Mt min max; '
          f'the joint loop alone stable for inertia scales in (of {SCALES[0]}..{SCALES[-1]}) '
          'with 0, 1, 2 extra samples of delay')
    for j in range(7):
        scales = ' '.join('%.2f-%.2f' % stable_scales(values, j, ts, d) for d in (0, 1, 2))
        print(f'{j + 1:5d}  {diagonal[:, j].min():6.3f} {diagonal[:, j].max():6.3f}  '
              f'{ratios[:, j].min():6.3f} {ratios[:, j].max():6.3f}  {scales}')
    b0 = torque_per_amp[:7] * np.diag(ready_inverse)
    print('dG/dq at ready, largest abs entry (N m/rad):', f'{abs(stiffness).max():.3g}')
    print('one arm linearized at ready, every joint under its ADRC: spectral radius with '
          '0, 1, 2, 3 extra samples of delay')
    cases = (('(M + A) diagonal only, no gravity', np.diag(np.diag(ready_inertia)),
              0.0 * stiffness, None),
             ('(M + A) coupled, no gravity', ready_inertia, 0.0 * stiffness, None),
             ('(M + A) coupled, gravity dG/dq', ready_inertia, stiffness, None),
             ('(M + A) coupled, gravity, b0 = n Kt [(M + A)^-1]_jj', ready_inertia,
              stiffness, b0))
    for label, inertia, stiff, gains in cases:
        radii = [coupled_radius(values, ts, inertia, stiff, d, gains) for d in (0, 1, 2, 3)]
        print(f'  {label}: ' + ', '.join(f'{r:.4f}' for r in radii))
    if args.b0:
        print('b0 (rad/(s^2 A)) = n Kt [(M + A)^-1]_jj at ready, both arms:',
              '[' + ', '.join(f'{v:.6g}' for v in np.tile(b0, 2)) + ']')
        nominal = ', '.join(f'{v:.6g}' for v in torque_per_amp / mt)
        print(f'nominal a = n Kt / Mt: [{nominal}]')
    return 0


if __name__ == '__main__':
    sys.exit(main())
