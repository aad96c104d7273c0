"""scripts/tune_adrc_ideal_issue14.py: its loop algebra against tune_pid_rc.LinearLoop, and
the figures docs/pid_rc_tuning.md and docs/experiments.md quote for the chosen ADRC gains."""

import importlib.util
import math
from pathlib import Path
import sys

import numpy as np
import pytest

from absmc_common import graph
from absmc_experiment.scenario import Scenario

SCRIPTS = Path(__file__).resolve().parents[1] / 'scripts'


@pytest.fixture(scope='module')
def script():
    sys.path.insert(0, str(SCRIPTS))
    spec = importlib.util.spec_from_file_location(
        'tune_adrc_ideal_issue14', SCRIPTS / 'tune_adrc_ideal_issue14.py')
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope='module')
def paper_sim(script):
    return script.base.controller_setup(Scenario.load('paper_sim'))


@pytest.mark.parametrize('q0', (0.0, 1.0))
def test_the_pid_through_the_state_space_path_gives_linear_loops_figures(script, paper_sim, q0):
    model, ts, omega, _ = paper_sim
    reference = script.base.LinearLoop(model, q0, ts)
    kp, ki, kd = 7.15, 626.0, 0.498
    ms, gain, radius = script.Loop(model, q0, ts).figures(
        script.pid_state_space(model, ts, kp, ki, kd), omega)
    assert ms == pytest.approx(float(np.abs(1.0 / (1.0 + reference.loop(kp, ki, kd)[0])).max()),
                               rel=1e-9)
    assert gain == pytest.approx(reference.disturbance_gain(kp, ki, kd, omega), rel=1e-9)
    assert radius == pytest.approx(max(reference.spectral_radius(kp, ki, kd, d) for d in (0, 1)),
                                   rel=1e-9)


def test_the_frozen_ideal_adrc_gains_meet_the_envelope(script, paper_sim):
    model, ts, omega, _ = paper_sim
    for q0 in (0.0, 1.0):
        controller = script.adrc_state_space(model, ts, 253.0, 245.0, 1260.0)
        ms, gain, radius = script.Loop(model, q0, ts).figures(controller, omega)
        assert 1.99 < ms <= 2.0 and radius < 1.0
        assert gain == pytest.approx(3.21e-8, rel=5e-3)
        derived = script.Loop(model, q0, ts).figures(
            script.adrc_state_space(model, ts, 50.0, 300.0, 500.0), omega)
        assert derived[0] == pytest.approx(1.835, abs=1e-3)
        assert derived[1] == pytest.approx(1.67e-6, rel=5e-3)


def test_the_acceleration_gain_is_the_dual_arm_tables(script):
    # docs/experiments.md: the PID of joint 1, |q/d2| predicted 1.061e-6 rad per rad/s^2
    scenario = Scenario.load('exp1_circle')
    values = scenario.nodes[graph.NODE_CONTROLLER]
    model = script.joint_model(values, 0)
    ts = scenario.sample_period
    loop = script.Loop(model, 0.0, ts)
    gain = loop.acceleration_gain(script.pid_state_space(model, ts, 590.0, 66100.0, 7.12),
                                  2.0 * math.pi / 5.0)
    assert gain == pytest.approx(1.061e-6, rel=1e-3)
    # the single-link ADRC gains: stable on joint 3's nominal model, unstable at half its
    # inertia (docs/experiments.md, exp1_circle with six controllers)
    values_3 = script.joint_model(values, 2)
    controller = script.adrc_state_space(values_3, ts, 50.0, 300.0, 500.0)
    assert script.Loop(values_3, 0.0, ts).radius(controller) < 1.0
    assert script.Loop(script.joint_model(values, 2, 0.5), 0.0, ts).radius(controller) > 1.0
