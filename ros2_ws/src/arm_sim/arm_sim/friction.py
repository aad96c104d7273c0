"""Joint friction beyond the viscous term: Coulomb, Stribeck and real stiction (ROS-free).

The law (per joint, at the joint side; the viscous -B*dq stays the plant's own term)::

    moving (dq != 0):  tau_f = -sign(dq) * (Fc + (Fs - Fc) * exp(-(dq/vs)^2))
    at rest (dq == 0): tau_f = -tau_net        if |tau_net| <= Fs   (stuck: q'' = 0)
                       tau_f = -sign(tau_net) * Fs                  (breaking away)

with Fc the Coulomb torque, Fs >= Fc the breakaway (static) torque, vs the Stribeck velocity
(vs = 0: no Stribeck drop, the level is Fc as soon as the joint moves) and tau_net every
other torque on the joint. This is Karnopp's stick/slip model: a joint at rest stays exactly
at rest (its position is not integrated at all) until the net torque exceeds Fs, and a
moving joint whose velocity reaches zero sticks there unless the net torque then exceeds
Fs, in which case it reverses. There is no smooth tanh or velocity band that would let a
joint creep under a torque below breakaway.

Integration of a decoupled joint (:func:`stick_slip_substep`, used by the analytic plant):
within one RK4 step the friction's sign is held (the direction of motion at the step's
start, or of the net torque when breaking away), so the right-hand side is smooth over the
step. If the velocity's sign changes over the step, the crossing is located by linear
interpolation of the velocity, the step is redone up to the crossing (RK4 over that
fraction), the velocity is set to exactly zero there, and the rest of the step continues as
stuck (the current alone is integrated, q and dq held) or as slip in the new direction. The
coupled plants use the same law with their own constrained dynamics (see their modules).
"""

import math

import numpy as np

from arm_sim.errors import ArmSimError

# Most zero crossings one RK4 step may resolve (a stick, then a reversal, and so on).
MAX_EVENTS = 4


class JointFriction:
    """Coulomb + Stribeck friction with stiction, per joint, in N*m (joint side).

    Parameters
    ----------
    coulomb : array_like, shape (n,)
        Coulomb torque Fc in N*m (>= 0).
    breakaway : array_like, shape (n,)
        Breakaway torque Fs in N*m; 0 means Fc. Must be >= Fc where given.
    stribeck_velocity : array_like, shape (n,)
        Stribeck velocity vs in rad/s (>= 0; 0: no Stribeck drop).

    Raises
    ------
    ArmSimError
        For a negative or non-finite value, or a breakaway below the Coulomb torque.
    """

    def __init__(self, coulomb, breakaway, stribeck_velocity):
        fc = np.array(coulomb, dtype=float).reshape(-1)
        fs = np.array(breakaway, dtype=float).reshape(-1)
        vs = np.array(stribeck_velocity, dtype=float).reshape(-1)
        for name, value in (('friction.coulomb', fc), ('friction.breakaway', fs),
                            ('friction.stribeck_velocity', vs)):
            if value.shape != fc.shape or not np.all(np.isfinite(value)) \
                    or np.any(value < 0.0):
                raise ArmSimError(f'{name}: expected {fc.size} finite values >= 0, got '
                                  f'{value.tolist()}')
        fs = np.where(fs > 0.0, fs, fc)
        if np.any(fs < fc):
            raise ArmSimError(f'friction.breakaway {fs.tolist()} N*m: expected >= '
                              f'friction.coulomb {fc.tolist()} N*m (or 0)')
        self.coulomb = fc
        self.breakaway = fs
        self.stribeck_velocity = vs

    @property
    def joint_count(self):
        """Number of joints n."""
        return self.coulomb.size

    @property
    def enabled(self):
        """True when some joint has Coulomb or breakaway friction."""
        return bool(np.any(self.breakaway > 0.0))

    def level(self, speed):
        """Friction magnitude in N*m of joints moving at |dq| = ``speed`` (n,), rad/s."""
        speed = np.abs(np.asarray(speed, dtype=float))
        vs = self.stribeck_velocity
        drop = np.zeros_like(speed)
        moving = vs > 0.0
        drop[moving] = np.exp(-(speed[moving] / vs[moving]) ** 2)
        return self.coulomb + (self.breakaway - self.coulomb) * drop

    def sliding_torque(self, velocity, direction=None):
        """Friction torque (n,) in N*m of moving joints, opposing ``direction``.

        Parameters
        ----------
        velocity : array_like, shape (n,)
            Joint velocities in rad/s (their magnitude sets the Stribeck level).
        direction : array_like, shape (n,), optional
            +1 or -1 per joint, the direction of motion held over a step; by default
            sign(velocity) (0 for a joint at rest: no torque, see :meth:`stuck`).
        """
        velocity = np.asarray(velocity, dtype=float)
        sign = np.sign(velocity) if direction is None else np.asarray(direction, float)
        return -sign * self.level(velocity)

    def stuck(self, velocity, net_torque):
        """Joints that stay at rest: dq == 0 exactly and |net torque| <= breakaway, (n,) bool.

        Parameters
        ----------
        velocity : array_like, shape (n,)
            rad/s.
        net_torque : array_like, shape (n,)
            Every torque on the joint except this friction, N*m.
        """
        return (np.asarray(velocity) == 0.0) & (np.abs(net_torque) <= self.breakaway)

    def torque(self, velocity, net_torque):
        """The friction torque (n,) in N*m at a sample, by the stick/slip law.

        Moving joints: :meth:`sliding_torque`; joints at rest: -net_torque where it is within
        breakaway (stuck), else -sign(net_torque)*Fs (breaking away).

        Parameters
        ----------
        velocity, net_torque : array_like, shape (n,)
            rad/s, and every other torque on the joint in N*m.
        """
        velocity = np.asarray(velocity, dtype=float)
        net = np.asarray(net_torque, dtype=float)
        at_rest = np.where(np.abs(net) <= self.breakaway, -net, -np.sign(net) * self.breakaway)
        return np.where(velocity == 0.0, at_rest, self.sliding_torque(velocity))

    def scaled(self, inertia):
        """Per-joint (Fc/Mt, Fs/Mt, vs) as Python float tuples, in rad/s² and rad/s.

        For the analytic plant, whose equation is written per unit inertia.
        """
        mt = np.asarray(inertia, dtype=float)
        return tuple(zip((self.coulomb / mt).tolist(), (self.breakaway / mt).tolist(),
                         self.stribeck_velocity.tolist()))


def level(fc, fs, vs, speed):
    """Scalar friction magnitude (units of fc) at |velocity| ``speed``: Fc + Stribeck."""
    if vs > 0.0:
        return fc + (fs - fc) * math.exp(-(speed / vs) ** 2)
    return fc


def _interpolate(d, x):
    """Value at fraction x of a step of a term given at the step's (start, middle, end)."""
    d0, dm, d1 = d
    return d0 * (1.0 - x) * (1.0 - 2.0 * x) + dm * 4.0 * x * (1.0 - x) + d1 * x * (2.0 * x - 1.0)


def _rk4(x, h, u, d2, d3, coefficients, friction, direction):
    """One RK4 step of (q, dq, i) with the friction's sign held at ``direction``."""
    a, b, c, g, r_l, kb_l = coefficients
    fc, fs, vs = friction
    # Written out on floats (this runs 4 times per joint per sample).
    # Without a Stribeck velocity the drop is 0 (and exp(0) = 1 harmless).
    drop = direction * (fs - fc) if vs > 0.0 else 0.0
    inverse = 1.0 / (vs * vs) if vs > 0.0 else 0.0
    base = direction * fc
    q, dq, i = x
    d2a, d2m, d2b = d2
    d3a, d3m, d3b = d3
    exp = math.exp
    sin = math.sin
    w1 = a * i - b * dq + c * sin(q) + d2a - base - drop * exp(-dq * dq * inverse)
    i1 = -r_l * i - kb_l * dq + g * (u - d3a)
    qa, wa, ia = q + 0.5 * h * dq, dq + 0.5 * h * w1, i + 0.5 * h * i1
    w2 = a * ia - b * wa + c * sin(qa) + d2m - base - drop * exp(-wa * wa * inverse)
    i2 = -r_l * ia - kb_l * wa + g * (u - d3m)
    qb, wb, ib = q + 0.5 * h * wa, dq + 0.5 * h * w2, i + 0.5 * h * i2
    w3 = a * ib - b * wb + c * sin(qb) + d2m - base - drop * exp(-wb * wb * inverse)
    i3 = -r_l * ib - kb_l * wb + g * (u - d3m)
    qc, wc, ic = q + h * wb, dq + h * w3, i + h * i3
    w4 = a * ic - b * wc + c * sin(qc) + d2b - base - drop * exp(-wc * wc * inverse)
    i4 = -r_l * ic - kb_l * wc + g * (u - d3b)
    return (q + (h / 6.0) * (dq + 2.0 * wa + 2.0 * wb + wc),
            dq + (h / 6.0) * (w1 + 2.0 * w2 + 2.0 * w3 + w4),
            i + (h / 6.0) * (i1 + 2.0 * i2 + 2.0 * i3 + i4))


def _rk4_current(i, h, u, d3, coefficients):
    """One RK4 step of the current of a stuck joint (dq = 0)."""
    _, _, _, g, r_l, _ = coefficients
    d3a, d3m, d3b = d3
    i1 = -r_l * i + g * (u - d3a)
    i2 = -r_l * (i + 0.5 * h * i1) + g * (u - d3m)
    i3 = -r_l * (i + 0.5 * h * i2) + g * (u - d3m)
    i4 = -r_l * (i + h * i3) + g * (u - d3b)
    return i + (h / 6.0) * (i1 + 2.0 * i2 + 2.0 * i3 + i4)


def _part(d, x0, x1):
    """(start, middle, end) values over the fraction [x0, x1] of a step."""
    if x0 == 0.0 and x1 == 1.0:
        return d
    return _interpolate(d, x0), _interpolate(d, 0.5 * (x0 + x1)), _interpolate(d, x1)


def stick_slip_substep(x, h, u, d2, d3, coefficients, friction):
    """One RK4 step of a decoupled DC-motor joint (eq. 1) with stick/slip friction.

    Parameters
    ----------
    x : tuple of float
        (q rad, dq rad/s, i A) at the step's start; a joint at rest (dq exactly 0) is
        stuck unless the net torque exceeds breakaway.
    h : float
        Step in s.
    u : float
        Voltage in V, held over the step.
    d2, d3 : tuple of float
        The acceleration disturbance (rad/s², torque disturbances included) and d3 (V) at
        the step's start, middle and end.
    coefficients : tuple of float
        (a, b, c, g, R/L, Kb/L) of :class:`absmc_common.motor_model.MotorJointModel`.
    friction : tuple of float
        (Fc/Mt, Fs/Mt, vs): Coulomb and breakaway levels per unit inertia (rad/s²) and the
        Stribeck velocity (rad/s).

    Returns
    -------
    tuple
        ((q, dq, i) at the step's end, whether the joint is stuck at the step's end).
    """
    a, _, c, _, _, _ = coefficients
    fs = friction[1]
    start = 0.0
    q, dq, i = x
    for _ in range(MAX_EVENTS):
        part2, part3 = _part(d2, start, 1.0), _part(d3, start, 1.0)
        span = (1.0 - start) * h
        if dq == 0.0:
            net = a * i + c * math.sin(q) + part2[0]
            if abs(net) <= fs:
                return (q, 0.0, _rk4_current(i, span, u, part3, coefficients)), True
            direction = 1.0 if net > 0.0 else -1.0
        else:
            direction = 1.0 if dq > 0.0 else -1.0
        end = _rk4((q, dq, i), span, u, part2, part3, coefficients, friction, direction)
        if end[1] * direction > 0.0:
            return end, False
        # The velocity reached zero inside the step: redo the step up to the crossing.
        theta = dq / (dq - end[1]) if dq != 0.0 else 0.0
        if theta <= 0.0:
            # Broke away and was stopped again at once (friction won within the step).
            return (q, 0.0, _rk4_current(i, span, u, part3, coefficients)), True
        crossing = start + theta * (1.0 - start)
        q, _, i = _rk4((q, dq, i), theta * span, u, _part(d2, start, crossing),
                       _part(d3, start, crossing), coefficients, friction, direction)
        dq = 0.0
        start = crossing
    # Too many events in one step (chattering through zero): hold the joint for the rest.
    part3 = _part(d3, start, 1.0)
    return (q, 0.0, _rk4_current(i, (1.0 - start) * h, u, part3, coefficients)), True
