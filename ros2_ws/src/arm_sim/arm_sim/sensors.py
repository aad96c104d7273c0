"""The drive's sensors: encoder, velocity estimate, current sensor, delay (ROS-free).

What the plant reports for a sample, per joint, from the true state (q, dq, i):

- position: the encoder's, quantised to the nearest count of a joint-side resolution
  2*pi/(counts per motor revolution * gear ratio) (counts 0: the exact position);
- velocity: ``'true'``, the true velocity; or ``'difference'``, as a drive reports it: the
  backward difference of the quantised position over Ts, low-passed by a first-order filter
  of corner fc (v_k = v_(k-1) + alpha*(raw_k - v_(k-1)), alpha = 1 - exp(-2*pi*fc*Ts), the
  exact discretisation of 1/(1 + s/(2*pi*fc)) for a raw value held over the sample;
  fc = 0: unfiltered). At sample 0 the difference and the filter start from the true
  initial velocity (the drive ran before t = 0);
- current: the true current plus Gaussian sensor noise (standard deviation sigma), then an
  ADC of b bits over +-full scale: rounded to the LSB 2*FS/2^b and clipped to +-FS
  (b = 0: no quantisation);
- delay: the whole measurement of d samples ago (the sample-0 measurement before that).

Randomness: one numpy SeedSequence from the plant's seed, on a stream of its own
(``SeedSequence(seed, spawn_key=(SENSOR_STREAM,))``, so that other users of the same seed,
a model error drawn from it for example, never draw the same numbers), spawned into one
child per random element (the current noise of joint j is child j), each a Generator; when some
joint has noise, every joint's generator draws once per sample (sigma 0 or not), so the same
seed gives the same numbers bit for bit. Sensors are sampled once
per sample (:meth:`Sensors.sample`), so reading the measurement twice gives the same array.
"""

from collections import deque
import math

import numpy as np

from arm_sim.errors import ArmSimError

VELOCITY_SOURCES = ('true', 'difference')
# The sensors' branch of the seed's SeedSequence (an arbitrary key, far from the small
# spawn indices 0, 1, ... that SeedSequence(seed).spawn() hands out).
SENSOR_STREAM = 0x53454E53


def encoder_resolution(counts, gear_ratio):
    """Joint-side resolution 2*pi/(counts*gear ratio) in rad (n,); 0 where counts is 0."""
    counts = np.asarray(counts, dtype=float)
    gear = np.broadcast_to(np.asarray(gear_ratio, dtype=float), counts.shape)
    resolution = np.zeros(counts.shape)
    on = counts > 0.0
    resolution[on] = 2.0 * math.pi / (counts[on] * gear[on])
    return resolution


def quantise(value, step):
    """``value`` rounded to the nearest multiple of ``step`` (n,); unchanged where step is 0."""
    value = np.asarray(value, dtype=float)
    safe = np.where(step > 0.0, step, 1.0)
    return np.where(step > 0.0, np.floor(value / safe + 0.5) * safe, value)


class Sensors:
    """Encoder, velocity estimate, current sensor and measurement delay of n joints.

    Parameters
    ----------
    joint_count : int
        n.
    period : float
        Ts in s.
    encoder_resolution : array_like, shape (n,)
        Joint-side position step in rad; 0: exact (see :func:`encoder_resolution`).
    velocity_source : {'true', 'difference'}
    velocity_filter_hz : float
        Corner of the velocity low-pass in Hz; 0: the raw difference.
    current_noise : array_like, shape (n,)
        Standard deviation of the current-sensor noise in A.
    current_full_scale : array_like, shape (n,)
        The ADC's range +-FS in A (> 0 where adc_bits > 0).
    adc_bits : int
        ADC resolution; 0: no quantisation.
    delay : int
        Measurement delay in samples (>= 0).
    seed : int
        Seed of the noise generators (>= 0).

    Raises
    ------
    ArmSimError
        For a value out of its range, named with its parameter.
    """

    def __init__(self, joint_count, period, encoder_resolution=0.0, velocity_source='true',
                 velocity_filter_hz=0.0, current_noise=0.0, current_full_scale=0.0,
                 adc_bits=0, delay=0, seed=0):
        n = int(joint_count)
        self.period = float(period)

        def array(name, value):
            result = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
            if not np.all(np.isfinite(result)) or np.any(result < 0.0):
                raise ArmSimError(f'{name}: expected {n} finite values >= 0, got '
                                  f'{result.tolist()}')
            return result

        self.resolution = array('sensor.encoder_counts', encoder_resolution)
        if velocity_source not in VELOCITY_SOURCES:
            raise ArmSimError(f'sensor.velocity_source {velocity_source!r}: expected one of '
                              + ', '.join(VELOCITY_SOURCES))
        self.velocity_source = velocity_source
        if not (math.isfinite(velocity_filter_hz) and velocity_filter_hz >= 0.0):
            raise ArmSimError(f'sensor.velocity_filter_hz: expected a finite value >= 0 Hz, '
                              f'got {velocity_filter_hz!r}')
        self.filter_hz = float(velocity_filter_hz)
        self.alpha = (1.0 - math.exp(-2.0 * math.pi * self.filter_hz * self.period)
                      if self.filter_hz > 0.0 else 1.0)
        self.noise = array('sensor.current_noise', current_noise)
        self.full_scale = array('sensor.current_full_scale', current_full_scale)
        for name, value in (('sensor.current_adc_bits', adc_bits), ('sensor.delay', delay),
                            ('seed', seed)):
            if int(value) != value or value < 0:
                raise ArmSimError(f'{name}: expected an integer >= 0, got {value!r}')
        self.adc_bits = int(adc_bits)
        if self.adc_bits and np.any(self.full_scale <= 0.0):
            raise ArmSimError(f'sensor.current_full_scale {self.full_scale.tolist()} A: '
                              'expected > 0 for every joint when sensor.current_adc_bits > 0')
        self.lsb = (2.0 * self.full_scale / 2.0 ** self.adc_bits if self.adc_bits
                    else np.zeros(n))
        self.delay = int(delay)
        self.seed = int(seed)
        self._noise_on = bool(np.any(self.noise > 0.0))
        self._resolution = self.resolution.tolist()
        self._noise = self.noise.tolist()
        self._lsb = self.lsb.tolist()
        self._full_scale = self.full_scale.tolist()
        self._generators = [np.random.default_rng(child) for child in
                            np.random.SeedSequence(self.seed, spawn_key=(SENSOR_STREAM,)).spawn(n)]
        self._history = deque(maxlen=self.delay + 1)
        self._previous_position = None
        self._velocity = None
        self.measurement = None

    @property
    def ideal(self):
        """True when every element is off: the measurement is the true state."""
        return not (np.any(self.resolution > 0.0) or self.velocity_source != 'true'
                    or self._noise_on or self.adc_bits or self.delay)

    def sample(self, state):
        """Measure the true ``state`` (3, n) of the current sample; returns the (3, n) report.

        Call once per sample, in order (the velocity estimate, the noise generators and the
        delay line advance by one sample per call).
        """
        # Per joint on floats: for the few joints of these plants numpy's per-call cost
        # would exceed the arithmetic.
        q, dq, i = (row.tolist() for row in np.asarray(state, dtype=float))
        floor = math.floor
        position = [floor(x / r + 0.5) * r if r > 0.0 else x
                    for x, r in zip(q, self._resolution)]
        if self.velocity_source == 'difference':
            if self._previous_position is None:
                self._velocity = list(dq)
            else:
                alpha, rate = self.alpha, 1.0 / self.period
                self._velocity = [v + alpha * ((x - p) * rate - v) for v, x, p in zip(
                    self._velocity, position, self._previous_position)]
            velocity = self._velocity
        else:
            velocity = dq
        self._previous_position = position
        if self._noise_on:
            i = [x + sigma * g.standard_normal()
                 for x, sigma, g in zip(i, self._noise, self._generators)]
        if self.adc_bits:
            i = [min(max(floor(x / lsb + 0.5) * lsb, -fs), fs)
                 for x, lsb, fs in zip(i, self._lsb, self._full_scale)]
        self._history.append(np.array((position, velocity, i)))
        self.measurement = self._history[0]
        return self.measurement
