"""The power stage of the servo drives: delay, slew, supply and current limit (ROS-free).

What a drive applies to the motor for the command it received, per joint, in this order:

1. command delay: the command of d samples ago (zeros before the first d commands); with
   jitter J, each command takes d + j samples to arrive, j drawn uniformly from 0..J per
   command from a seeded stream (as a network would delay it), and the drive applies the
   newest command that has arrived (a command overtaken by a newer one is never applied;
   the last one is held while none arrives), deterministic for a seed;
2. slew limit: at most slew_rate*Ts away from the voltage applied over the last sample;
3. supply saturation: clamped to +-supply_voltage;
4. current limit by voltage foldback: clamped to the band that keeps the motor current
   within +-peak_current at the end of the sample. With the velocity dq, the current i0
   and the voltage disturbance d3 at the sample's start and the voltage held,
   L*i' = -R*i - Kb*dq + u - d3 gives i(Ts) = i_inf + (i0 - i_inf)*e,
   i_inf = (u - d3 - Kb*dq)/R, e = exp(-R*Ts/L); i(Ts) = +-Ipk for
   u = R*(+-Ipk - i0*e)/(1 - e) + Kb*dq + d3. The current moves monotonically toward i_inf
   over the sample, so it stays within the band throughout (dq and d3 constant over the
   sample); a current already beyond the peak is driven back. This is the drive's fast
   inner current loop seen at the sample rate: a current loop is feedback, running far
   faster than the 1 kHz position loop, so it holds its limit whatever the back-EMF and
   the voltage disturbance are; it is modelled by the band computed from the true
   current, velocity and d3 (a band that ignored d3 would cap the current at
   Ipk - d3*(1 - e)/R instead: 2.5 - 0.96*d3 A on Table I's motor, below zero at 3 V).

The command_limit guard of :class:`arm_sim.plant.DriveLimits` (bad input) acts before
all of these and is separate.
"""

from collections import deque

import numpy as np

from arm_sim.errors import ArmSimError

# spawn_key of the jitter's stream of the run's seed (ASCII 'JITT'): apart from the sensors'
# and the model error's streams.
JITTER_STREAM = 0x4A495454


class PowerStage:
    """Per-joint drive limits; every element off (0) is the ideal drive.

    Parameters
    ----------
    resistance, back_emf, inductance : array_like, shape (n,)
        R in ohm, Kb in V*s/rad (joint side), L in H of the true motors.
    period : float
        Ts in s.
    supply_voltage : array_like, shape (n,)
        V; 0: no saturation.
    peak_current : array_like, shape (n,)
        A; 0: no current limit.
    slew_rate : array_like, shape (n,)
        V/s; 0: no slew limit.
    command_delay : int
        Samples (>= 0).
    command_jitter : int
        Largest extra delay in samples (>= 0), drawn per command.
    seed : int
        The run's seed; the jitter draws from ``SeedSequence(seed,
        spawn_key=(JITTER_STREAM,))``, a stream no other element uses.

    Attributes
    ----------
    saturated_samples, current_limited_samples : int
        Samples in which some joint was clamped at the supply or by the current limit.
    """

    def __init__(self, resistance, back_emf, inductance, period, supply_voltage=0.0,
                 peak_current=0.0, slew_rate=0.0, command_delay=0, command_jitter=0,
                 seed=0):
        r = np.asarray(resistance, dtype=float)
        n = r.size
        arrays = {}
        for name, value in (('drive.supply_voltage', supply_voltage),
                            ('drive.peak_current', peak_current),
                            ('drive.slew_rate', slew_rate)):
            array = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
            if not np.all(np.isfinite(array)) or np.any(array < 0.0):
                raise ArmSimError(f'{name}: expected {n} finite values >= 0, got '
                                  f'{array.tolist()}')
            arrays[name] = array
        if int(command_delay) != command_delay or command_delay < 0:
            raise ArmSimError(f'drive.command_delay: expected an integer >= 0 samples, got '
                              f'{command_delay!r}')
        self.supply = arrays['drive.supply_voltage']
        self.peak = arrays['drive.peak_current']
        self.slew_step = arrays['drive.slew_rate'] * float(period)
        if int(command_jitter) != command_jitter or command_jitter < 0:
            raise ArmSimError(f'drive.command_jitter: expected an integer >= 0 samples, got '
                              f'{command_jitter!r}')
        self.delay = int(command_delay)
        self.jitter = int(command_jitter)
        self._rng = np.random.default_rng(
            np.random.SeedSequence(int(seed), spawn_key=(JITTER_STREAM,)))
        # jitter: (arrival sample, issue sample, command) in flight; the one applied
        self._in_flight = []
        self._issued = 0
        self._held = (-1, np.zeros(n))
        self._supply_on = bool(np.any(self.supply > 0.0))
        self._supply = np.where(self.supply > 0.0, self.supply, np.inf).tolist()
        self._peak_on = bool(np.any(self.peak > 0.0))
        self._peak = np.where(self.peak > 0.0, self.peak, np.inf).tolist()
        self._slew_on = bool(np.any(self.slew_step > 0.0))
        self._slew = np.where(self.slew_step > 0.0, self.slew_step, np.inf).tolist()
        decay = np.exp(-r * float(period) / np.asarray(inductance, dtype=float))
        self._decay = decay.tolist()
        self._gain = (r / (1.0 - decay)).tolist()
        self._back_emf = np.broadcast_to(np.asarray(back_emf, dtype=float), (n,)).tolist()
        self._queue = deque(np.zeros(n) for _ in range(self.delay))
        self._previous = [0.0] * n
        self.saturated_samples = 0
        self.current_limited_samples = 0

    @property
    def ideal(self):
        """True when every element is off: apply() returns its command unchanged."""
        return not (self._supply_on or self._peak_on or self._slew_on or self.delay
                    or self.jitter)

    def _arrived(self, command):
        """The newest command arrived by this sample (jitter), V (n,)."""
        k = self._issued
        self._issued += 1
        arrival = k + self.delay + int(self._rng.integers(0, self.jitter + 1))
        self._in_flight.append((arrival, k, np.array(command, dtype=float)))
        arrived = [entry for entry in self._in_flight if entry[0] <= k]
        if arrived:
            newest = max(arrived, key=lambda entry: entry[1])
            if newest[1] > self._held[0]:
                self._held = (newest[1], newest[2])
            self._in_flight = [entry for entry in self._in_flight if entry[0] > k]
        return self._held[1]

    def foldback_band(self, velocity, current, voltage_disturbance=0.0):
        """(lower, upper) voltages (n,) that keep |i| <= peak_current over the sample, V.

        Parameters
        ----------
        velocity, current : array_like, shape (n,)
            dq (rad/s) and i (A) at the sample's start.
        voltage_disturbance : array_like, shape (n,)
            d3 (V) at the sample's start.
        """
        emf = (np.asarray(self._back_emf) * np.asarray(velocity, dtype=float)
               + voltage_disturbance)
        held = np.asarray(current, dtype=float) * np.asarray(self._decay)
        gain, peak = np.asarray(self._gain), np.asarray(self._peak)
        return gain * (-peak - held) + emf, gain * (peak - held) + emf

    def apply(self, command, velocity, current, voltage_disturbance=None):
        """The voltages (n,) applied over the coming sample for ``command`` (n,), V.

        Parameters
        ----------
        command : ndarray, shape (n,)
            After the command_limit guard, V.
        velocity, current : ndarray, shape (n,)
            True joint velocity (rad/s) and motor current (A) at the sample's start.
        voltage_disturbance : ndarray, shape (n,), optional
            True d3 (V) at the sample's start (None: 0).
        """
        u = command
        if self.jitter:
            u = self._arrived(command)
        elif self.delay:
            self._queue.append(np.array(command, dtype=float))
            u = self._queue.popleft()
        # Per joint on floats (numpy's per-call cost exceeds the arithmetic for few joints).
        u = u.tolist()
        if self._slew_on:
            u = [min(max(x, p - s), p + s) for x, p, s in zip(u, self._previous, self._slew)]
        if self._supply_on:
            clamped = [min(max(x, -s), s) for x, s in zip(u, self._supply)]
            self.saturated_samples += clamped != u
            u = clamped
        if self._peak_on:
            folded = []
            d3 = ([0.0] * len(u) if voltage_disturbance is None
                  else np.asarray(voltage_disturbance, dtype=float).tolist())
            for x, v, c, d, k, g, e, p, s in zip(u, velocity.tolist(), current.tolist(), d3,
                                                 self._back_emf, self._gain, self._decay,
                                                 self._peak, self._supply):
                emf, held = k * v + d, c * e
                # The foldback can only lower the magnitude the supply allows.
                lower = min(max(g * (-p - held) + emf, -s), s)
                upper = min(max(g * (p - held) + emf, -s), s)
                folded.append(min(max(x, lower), upper))
            self.current_limited_samples += folded != u
            u = folded
        self._previous = u
        return np.array(u)
