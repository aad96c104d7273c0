"""The dual arm's friction solve is the plain active-set method, bit for bit.

friction_torques skips the lstsq that would only confirm the working set's minimum after a
full step (decided from a bound on the block's singular values) and calls numpy's gelsd
gufunc directly: every realistic dual-arm figure depends on it taking the same path with
the same floating-point operations as the method solved at every iteration, which
_reference below is (the solver of commit 3fc944c, its statements verbatim).
"""

import warnings

import numpy as np
import pytest

from arm_sim import dual_arm_plant as dap
from arm_sim import friction_solve as fs
from arm_sim import rigid_body
from arm_sim.disturbances import DisturbanceSet
from arm_sim.friction import JointFriction
from dual_arm_description import robot_model

N = 14


def _reference(coupling, offset, limit, start, fixed):
    torque = start.copy()
    bound = fixed | (np.abs(torque) >= limit)
    scale = 1.0 + np.max(np.abs(offset))
    tolerance = fs.FRICTION_TOLERANCE * scale
    for _ in range(fs.FRICTION_ITERATIONS):
        gradient = coupling @ torque + offset
        free = ~bound
        step = np.zeros_like(torque)
        if free.any():
            block = coupling[np.ix_(free, free)]
            solution = np.linalg.lstsq(block, -gradient[free],
                                       rcond=fs.DEPENDENT_ROWS_RCOND)[0]
            residual = -gradient[free] - block @ solution
            if np.max(np.abs(residual)) > tolerance:
                solution = residual
                ray = True
            else:
                ray = False
            step[free] = solution
        if not free.any() or (not ray and np.max(np.abs(step)) <= fs.FRICTION_STEP_FLOOR
                              * (1.0 + np.max(limit))):
            inward = np.where(bound & ~fixed, np.sign(torque) * gradient, 0.0)
            inward[limit == 0.0] = 0.0
            k = int(np.argmax(inward))
            if inward[k] <= tolerance:
                return torque, True
            bound[k] = False
            continue
        room = np.full(torque.shape, np.inf)
        up = step > 0.0
        down = step < 0.0
        room[up] = (limit[up] - torque[up]) / step[up]
        room[down] = (-limit[down] - torque[down]) / step[down]
        k = int(np.argmin(room))
        if ray or room[k] < 1.0:
            alpha = max(room[k], 0.0)
            torque = np.clip(torque + alpha * step, -limit, limit)
            torque[k] = limit[k] * np.sign(step[k])
            bound[k] = True
        else:
            torque = torque + step
    return torque, False


def _problem(rng, weld):
    """A random QP shaped as the plant's: P = (M + A)^-1 less the weld's rows, c in P's
    range; joints at rest (free, start 0) or moving (at their bound), some fixed, some
    without friction."""
    a = rng.normal(size=(N, N))
    mobility = np.linalg.inv(a @ a.T + N * rng.uniform(0.01, 1.0) * np.eye(N))
    coupling = mobility
    offset = rng.normal(size=N) * 10.0 ** rng.uniform(-2.0, 3.0)
    if weld:
        jacobian = rng.normal(size=(weld, N))
        weld_mobility = mobility @ jacobian.T
        gain = np.linalg.inv(jacobian @ weld_mobility)
        coupling = mobility - weld_mobility @ gain @ weld_mobility.T
        offset = offset - weld_mobility @ (gain @ (jacobian @ offset))
    limit = rng.uniform(0.0, 3.0, size=N) * 10.0 ** rng.uniform(-1.0, 1.0)
    limit[rng.random(N) < 0.1] = 0.0
    moving = rng.random(N) < rng.uniform(0.0, 1.0)
    start = np.where(moving, np.sign(rng.normal(size=N)) * limit, 0.0)
    fixed = moving & (rng.random(N) < 0.5) if rng.random() < 0.3 else np.zeros(N, bool)
    return coupling, offset, limit, start, fixed


@pytest.fixture
def skips(monkeypatch):
    """Counts the lstsq solves friction_torques skipped (its own _negligible, called
    through)."""
    count = []
    negligible = fs._negligible

    def counted(*args):
        result = negligible(*args)
        count.append(result)
        return result
    monkeypatch.setattr(fs, '_negligible', counted)
    return count


def _assert_same(problems):
    for k, problem in enumerate(problems):
        torque, resolved = fs.friction_torques(*problem)
        expected, expected_resolved = _reference(*problem)
        assert torque.tobytes() == expected.tobytes(), f'problem {k}'
        assert resolved == expected_resolved, f'problem {k}'


def test_random_problems_solve_bit_for_bit_as_the_reference(skips):
    rng = np.random.default_rng(12)
    _assert_same([_problem(rng, weld) for weld in (0, 6, 12) for _ in range(60)])
    assert sum(skips) > 60                      # the skipped confirmation was taken


@pytest.fixture(scope='module')
def plant_problems():
    """Every friction solve of 300 samples of the dual arm carrying the box (1 N*m Coulomb,
    1.25 N*m breakaway friction), its shoulders driven at 2 Hz: the plant's own inputs."""
    model = rigid_body.default_motor_model()
    ready = robot_model.posture('ready')
    friction = JointFriction([1.0] * N, [1.25] * N, [0.01] * N)
    plant = dap.DualArmPlant(model, DisturbanceSet(dap.JOINT_NAMES, ()),
                             np.vstack((ready, np.zeros(N), np.zeros(N))), 1_000_000,
                             substeps=2, box_mass=2.0, friction=friction)
    problems = []
    solve = dap.friction_torques

    def recorded(*args):
        problems.append(tuple(np.copy(a) for a in args))
        return solve(*args)
    dap.friction_torques = recorded
    try:
        hold = plant.hold_currents()
        plant.state = np.vstack((ready, np.zeros(N), hold))
        for k in range(300):
            u = model.r_over_l / model.g * hold
            u[[1, 8]] += np.sin(2.0 * np.pi * k * 1e-3 / 0.5)
            plant.step(u)
    finally:
        dap.friction_torques = solve
        plant.close()
    return problems


def test_the_plants_problems_solve_bit_for_bit_as_the_reference(plant_problems, skips):
    assert len(plant_problems) >= 600
    _assert_same(plant_problems)
    assert sum(skips) > 100


def test_lstsq_is_numpys_bit_for_bit():
    rng = np.random.default_rng(3)
    for size in range(1, N + 1):
        for rank in sorted({1, size // 2 + 1, size}):
            left = rng.normal(size=(size, rank))
            block = left @ left.T                     # positive semi-definite, this rank
            rhs = rng.normal(size=size)
            solution, sigma = fs._lstsq(block, rhs)
            expected = np.linalg.lstsq(block, rhs, rcond=fs.DEPENDENT_ROWS_RCOND)
            assert solution.tobytes() == expected[0].tobytes(), (size, rank)
            assert sigma.tobytes() == expected[3].tobytes(), (size, rank)


def test_lstsq_fails_as_numpy_does_without_a_warning():
    block = np.array([[1.0, np.nan], [0.0, 1.0]])
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        with pytest.raises(np.linalg.LinAlgError) as expected:
            np.linalg.lstsq(block, np.ones(2), rcond=fs.DEPENDENT_ROWS_RCOND)
        with pytest.raises(np.linalg.LinAlgError) as error:
            fs._lstsq(block, np.ones(2))
    assert str(error.value) == str(expected.value)


def test_a_negligible_solve_is_one_below_the_floor_and_tolerance():
    # The bound's claim against the solve it replaces, on rhs around the threshold: each
    # rhs found negligible gives a step <= floor and a residual <= tolerance.
    rng = np.random.default_rng(5)
    tolerance, floor = 1e-9, 1e-12
    found = []
    for _ in range(400):
        index = np.flatnonzero(rng.random(N) < 0.6)
        if not index.size:
            continue
        block = _problem(rng, weld=int(rng.choice([0, 6])))[0][np.ix_(index, index)]
        smallest = fs._smallest_kept(fs._lstsq(block, np.ones(index.size))[1])
        rhs = rng.normal(size=index.size) * 10.0 ** rng.uniform(-18.0, -11.0)
        found.append(fs._negligible(block, rhs, smallest, tolerance, floor))
        if found[-1]:
            solution = np.linalg.lstsq(block, rhs, rcond=fs.DEPENDENT_ROWS_RCOND)[0]
            assert np.abs(solution).max() <= floor
            assert np.abs(rhs - block @ solution).max() <= tolerance
    assert 50 < sum(found) < len(found) - 50        # both sides of the bound taken
    assert not fs._negligible(block, np.full(index.size, np.nan), smallest, tolerance,
                              floor)
