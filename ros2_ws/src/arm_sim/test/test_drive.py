"""The drive's power stage: supply clamp, current foldback, slew, delay; in the plant."""

import math

import numpy as np
import pytest

from absmc_common.motor_model import TABLE_I
from absmc_common.parameters import validate
from arm_sim.config import build_plant, PARAMETERS
from arm_sim.drive import JITTER_STREAM, PowerStage
from arm_sim.errors import ArmSimError

R, KB, L = TABLE_I['R'], TABLE_I['Kb'], TABLE_I['L']
TS = 1e-3


def stage(**kwargs):
    return PowerStage([R], [KB], [L], TS, **kwargs)


def test_all_off_is_ideal_and_returns_the_command():
    power = stage()
    assert power.ideal
    assert power.apply(np.array([123.0]), np.zeros(1), np.zeros(1)).tolist() == [123.0]


def test_voltage_clamped_at_the_supply():
    power = stage(supply_voltage=48.0)
    assert power.apply(np.array([60.0]), np.zeros(1), np.zeros(1)).tolist() == [48.0]
    assert power.apply(np.array([-50.0]), np.zeros(1), np.zeros(1)).tolist() == [-48.0]
    assert power.apply(np.array([12.5]), np.zeros(1), np.zeros(1)).tolist() == [12.5]
    assert power.saturated_samples == 2


def test_current_foldback_by_hand():
    # i0 = 2 A, dq = 10 rad/s, Ipk = 3 A: e = exp(-R*Ts/L) = exp(-0.075), the largest
    # voltage is R*(Ipk - i0*e)/(1 - e) + Kb*dq; the smallest R*(-Ipk - i0*e)/(1 - e) + Kb*dq.
    power = stage(supply_voltage=48.0, peak_current=3.0)
    e = math.exp(-R * TS / L)
    upper = R * (3.0 - 2.0 * e) / (1.0 - e) + KB * 10.0
    lower = R * (-3.0 - 2.0 * e) / (1.0 - e) + KB * 10.0
    assert power.apply(np.array([40.0]), np.array([10.0]), np.array([2.0]))[0] == \
        pytest.approx(upper, rel=1e-14)
    assert power.apply(np.array([-40.0]), np.array([10.0]), np.array([2.0]))[0] == \
        pytest.approx(lower, rel=1e-14)
    assert power.apply(np.array([1.0]), np.array([10.0]), np.array([2.0]))[0] == 1.0
    assert power.current_limited_samples == 2
    # That voltage brings the current exactly to the peak at the end of the sample (the
    # exact solution of L*i' = -R*i - Kb*dq + u over Ts with dq held).
    i_end = (upper - KB * 10.0) / R + (2.0 - (upper - KB * 10.0) / R) * e
    assert i_end == pytest.approx(3.0, rel=1e-12)


def test_slew_and_delay():
    power = stage(slew_rate=1000.0, command_delay=2)       # 1 V per 1 ms sample
    out = [power.apply(np.array([u]), np.zeros(1), np.zeros(1))[0]
           for u in (5.0, 5.0, 5.0, 5.0, 5.0, -5.0)]
    # Two samples of delay (zeros), then the 5 V step slewed at 1 V per sample.
    assert out == [0.0, 0.0, 1.0, 2.0, 3.0, 4.0]


def test_jitter_applies_the_newest_arrived_command_and_repeats_for_a_seed():
    # command k (value k) arrives at k + 1 + j_k, j_k uniform in 0..3 from the seed's
    # jitter stream: by hand from the same draws
    delay, jitter, seed, samples = 1, 3, 7, 200
    draws = np.random.default_rng(np.random.SeedSequence(
        seed, spawn_key=(JITTER_STREAM,))).integers(0, jitter + 1, size=samples)
    expected, held = [], (-1, 0.0)
    for k in range(samples):
        arrived = [i for i in range(k + 1) if i + delay + draws[i] <= k]
        if arrived and max(arrived) > held[0]:
            held = (max(arrived), float(max(arrived)))
        expected.append(held[1])

    def applied(seed):
        power = stage(command_delay=delay, command_jitter=jitter, seed=seed)
        assert not power.ideal
        return [power.apply(np.array([float(k)]), np.zeros(1), np.zeros(1))[0]
                for k in range(samples)]
    out = applied(seed)
    assert out == expected
    assert out == applied(seed) and out != applied(seed + 1)
    # never older than the last applied, at most delay + jitter samples old
    assert all(b >= a for a, b in zip(out, out[1:]))
    assert all(k - v <= delay + jitter for k, v in enumerate(out) if k >= delay + jitter)


def test_no_jitter_is_the_fixed_delay():
    plain, jittered = stage(command_delay=2), stage(command_delay=2, command_jitter=0, seed=9)
    for k in range(10):
        u = np.array([float(k)])
        assert plain.apply(u, np.zeros(1), np.zeros(1)).tolist() == \
            jittered.apply(u, np.zeros(1), np.zeros(1)).tolist()


def test_bad_values_refused():
    with pytest.raises(ArmSimError, match='drive.supply_voltage'):
        stage(supply_voltage=-1.0)
    with pytest.raises(ArmSimError, match='drive.command_delay'):
        stage(command_delay=1.5)
    with pytest.raises(ArmSimError, match='drive.command_jitter'):
        stage(command_jitter=-1)


def paper_plant(**overrides):
    values = validate(PARAMETERS, {'initial_position': [0.0], **overrides})
    return build_plant(values, ['joint_1'], 1_000_000)


def test_plant_reports_what_the_drive_applied_and_the_current_stays_at_the_peak():
    plant = paper_plant(**{'drive.supply_voltage': [48.0], 'drive.peak_current': [2.5]})
    peak = 0.0
    for _ in range(200):
        applied = plant.step([40.0])
        assert abs(applied[0]) <= 48.0 and applied[0] < 40.0
        peak = max(peak, abs(plant.state[2, 0]))
    # The foldback holds the current at the peak (the back-EMF changes within a sample,
    # so it may pass it by a hair).
    assert peak == pytest.approx(2.5, rel=1e-3)
    # Without the power stage the same command drives 40 V / 0.075 ohm toward 533 A.
    ideal = paper_plant()
    for _ in range(20):
        assert ideal.step([40.0]).tolist() == [40.0]
    assert ideal.state[2, 0] > 100.0


def test_foldback_holds_the_peak_under_a_voltage_disturbance():
    # d3 = 4 V (paper_sim's amplitude) held: the drive's current loop still reaches the peak
    # 2.5 A for a large command, and the band includes d3 by hand: upper = R*(Ipk - i0*e)/(1 - e)
    # + Kb*dq + d3.
    plant = paper_plant(**{'drive.supply_voltage': [48.0], 'drive.peak_current': [2.5],
                           'disturbances': ['joint_1 d3 constant value=4.0']})
    e = math.exp(-R * TS / L)
    for _ in range(300):
        _, dq, i = plant.state
        expected = R * (2.5 - i[0] * e) / (1.0 - e) + KB * dq[0] + 4.0
        applied = plant.step([45.0])
        assert applied[0] == pytest.approx(min(expected, 45.0), rel=1e-12)
    assert plant.state[2, 0] == pytest.approx(2.5, rel=1e-3)
    power = stage(peak_current=2.5)
    lower, upper = power.foldback_band([0.0], [0.0], [4.0])
    assert upper[0] - 4.0 == pytest.approx(R * 2.5 / (1.0 - e), rel=1e-14)
