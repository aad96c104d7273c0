"""The sensors: encoder step, velocity of a ramp, current ADC, delay, seeded noise."""

import math

import numpy as np
import pytest

from absmc_common.parameters import validate
from arm_sim.config import build_plant, PARAMETERS
from arm_sim.errors import ArmSimError
from arm_sim.sensors import encoder_resolution, SENSOR_STREAM, Sensors

TS = 1e-3


def state(q, dq=0.0, i=0.0):
    return np.array([[q], [dq], [i]], dtype=float)


def test_encoder_step():
    # 1000 counts per motor revolution through a 4:1 gear: 4000 per joint revolution.
    step = encoder_resolution([1000.0], [4.0])[0]
    assert step == 2.0 * math.pi / 4000.0
    sensors = Sensors(1, TS, encoder_resolution=[step])
    # Nearest count: just below half a count reads 0, just above reads one count.
    assert sensors.sample(state(0.49 * step))[0, 0] == 0.0
    assert sensors.sample(state(0.51 * step))[0, 0] == step
    assert sensors.sample(state(-1.6 * step))[0, 0] == -2.0 * step
    assert encoder_resolution([0.0], [4.0])[0] == 0.0


def test_velocity_of_a_ramp_by_hand():
    # q = 2 rad/s * t from rest at t = 0, exact encoder: the backward difference is 2 rad/s
    # from sample 1 on, and the filter (alpha = 1 - exp(-2*pi*fc*Ts)) gives
    # v_k = 2*(1 - (1 - alpha)^k), starting from the true initial velocity 0.
    fc = 100.0
    sensors = Sensors(1, TS, velocity_source='difference', velocity_filter_hz=fc)
    alpha = 1.0 - math.exp(-2.0 * math.pi * fc * TS)
    for k in range(20):
        measured = sensors.sample(state(2.0 * k * TS, 0.0 if k == 0 else 2.0))
        assert measured[1, 0] == pytest.approx(2.0 * (1.0 - (1.0 - alpha) ** k), rel=1e-9,
                                               abs=1e-12)
    # Unfiltered, with an encoder: the difference of the quantised positions over Ts.
    step = 1e-3
    raw = Sensors(1, TS, encoder_resolution=[step], velocity_source='difference')
    raw.sample(state(0.0))
    assert raw.sample(state(0.0026, 2.6))[1, 0] == pytest.approx(3.0 * step / TS, rel=1e-12)


def test_current_adc_and_full_scale():
    sensors = Sensors(1, TS, current_full_scale=[10.0], adc_bits=12)
    lsb = 20.0 / 4096.0
    assert sensors.sample(state(0.0, 0.0, 1.0))[2, 0] == pytest.approx(205 * lsb, rel=1e-15)
    assert sensors.sample(state(0.0, 0.0, 25.0))[2, 0] == 10.0
    assert sensors.sample(state(0.0, 0.0, -25.0))[2, 0] == -10.0
    with pytest.raises(ArmSimError, match='sensor.current_full_scale'):
        Sensors(1, TS, adc_bits=12)


def test_measurement_delay():
    sensors = Sensors(1, TS, delay=2)
    reads = [sensors.sample(state(float(k)))[0, 0] for k in range(5)]
    assert reads == [0.0, 0.0, 0.0, 1.0, 2.0]


def test_noise_is_seeded_and_drawn_once_per_sample():
    def noise(seed):
        sensors = Sensors(2, TS, current_noise=[0.1, 0.2], seed=seed)
        return np.array([sensors.sample(np.zeros((3, 2)))[2] for _ in range(200)])

    a, b, c = noise(7), noise(7), noise(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    # The standard deviations are the configured ones (200 draws: within 20 %).
    assert np.std(a, axis=0) == pytest.approx([0.1, 0.2], rel=0.2)
    # Joint j draws from child j of the sensors' stream of the seed's SeedSequence.
    stream = np.random.SeedSequence(7, spawn_key=(SENSOR_STREAM,))
    child = np.random.default_rng(stream.spawn(2)[1])
    assert a[0, 1] == 0.2 * child.standard_normal()


def realistic_values(seed):
    return validate(PARAMETERS, {
        'initial_position': [0.5], 'friction.coulomb': [0.08], 'friction.breakaway': [0.1],
        'friction.stribeck_velocity': [0.03], 'drive.supply_voltage': [48.0],
        'drive.peak_current': [2.5], 'sensor.encoder_counts': [2.0 ** 19],
        'sensor.velocity_source': 'difference', 'sensor.velocity_filter_hz': 250.0,
        'sensor.current_noise': [0.01], 'sensor.current_full_scale': [5.0],
        'sensor.current_adc_bits': 12, 'sensor.delay': 1, 'seed': seed})


def run(seed, steps=300):
    plant = build_plant(realistic_values(seed), ['joint_1'], 1_000_000)
    measured, true = [plant.measured_state], [plant.state.copy()]
    for k in range(steps):
        plant.step([2.0 * math.sin(0.01 * k)])
        measured.append(plant.measured_state)
        true.append(plant.state.copy())
    return np.array(measured), np.array(true), plant


def test_plant_seeded_determinism():
    measured_a, true_a, plant = run(3)
    measured_b, true_b, _ = run(3)
    measured_c, true_c, _ = run(4)
    assert not plant.sensors_ideal
    assert np.array_equal(measured_a, measured_b) and np.array_equal(true_a, true_b)
    assert not np.array_equal(measured_a[:, 2], measured_c[:, 2])
    # The noise does not reach the true plant here (no feedback): the truths are equal.
    assert np.array_equal(true_a, true_c)
    # Reading twice gives the same measurement.
    assert np.array_equal(plant.measured_state, plant.measured_state)


def test_ideal_plant_measures_its_state():
    plant = build_plant(validate(PARAMETERS, {'initial_position': [0.5]}), ['joint_1'],
                        1_000_000)
    assert plant.sensors_ideal and plant.sensors is None and plant.power is None
    plant.step([1.0])
    assert np.array_equal(plant.measured_state, plant.state)
