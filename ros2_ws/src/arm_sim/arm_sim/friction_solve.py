"""The dual arm's friction solve: a bound-constrained convex quadratic programme.

Pure numpy, no PyBullet: :class:`arm_sim.dual_arm_plant.DualArmPlant` builds P and c from
its closed-chain dynamics at every physics step and takes the friction torques this returns
(the law and its derivation: that class's ``_stick_slip`` and docs/robot.md).

Its cost is the dual arm's with friction (docs/robot.md): each step's active set starts
from the friction's direction, not the previous step's set, whose other path would change
the round-off of every realistic run; instead the lstsq that would only confirm the
minimum after a full step is skipped where a bound proves its outcome, and the others call
numpy's gelsd gufunc directly, so that the iterates are bit for bit those of solving every
iteration with np.linalg.lstsq (test/test_friction_solve.py).
"""

import numpy as np
from numpy.linalg import _umath_linalg

# np.linalg.lstsq's gufunc (gelsd): 'lstsq' in numpy 2, 'lstsq_m' (m <= n, as for square
# blocks) in numpy 1.x; None leaves np.linalg.lstsq in use.
_GUFUNC = getattr(_umath_linalg, 'lstsq', None) or getattr(_umath_linalg, 'lstsq_m', None)

# Singular values of P's blocks below this share of the largest are the weld's dependence,
# not stiffness (on exp3_box_realistic the genuine ones of the locked rows reach down to
# 1e-10, the dependent ones are below 1e-13, the round-off of J; numpy's default, eps*rows,
# kept those and amplified round-off up to 1e8 N); a gradient below
# FRICTION_TOLERANCE*(1 + |c|) (rad/s²) counts as 0, a step below
# FRICTION_STEP_FLOOR*(1 + F) (N·m) as none; the iterations are capped (never reached in
# the shipped scenarios; the plant counts them in unresolved_friction_solves).
DEPENDENT_ROWS_RCOND = 1e-11
FRICTION_TOLERANCE = 1e-9
FRICTION_STEP_FLOOR = 1e-12
FRICTION_ITERATIONS = 200


def _gufunc_agrees():
    """Whether the private gufunc is there and gives np.linalg.lstsq's result on a small
    rank-deficient case (another numpy may name or shape it differently)."""
    if _GUFUNC is None:
        return False
    block = np.array([[2.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 4.0]])
    block = np.vstack([block, block[0] + block[1]])[[0, 1, 3]]  # rows dependent
    rhs = np.array([1.0, -2.0, 0.5])
    try:
        solution, _, _, sigma = _GUFUNC(block, rhs[:, np.newaxis], DEPENDENT_ROWS_RCOND,
                                        signature='ddd->ddid')
    except (TypeError, ValueError):
        return False
    expected = np.linalg.lstsq(block, rhs, rcond=DEPENDENT_ROWS_RCOND)
    return (np.array_equal(solution[:, 0], expected[0])
            and np.array_equal(sigma, expected[3]))


def _lstsq(block, rhs):
    """np.linalg.lstsq(block, rhs, rcond=DEPENDENT_ROWS_RCOND) for a square block.

    The same LAPACK call (gelsd, through numpy's own gufunc), without np.linalg.lstsq's
    argument handling, which costs about as much as the solve at these sizes. A failure
    (non-finite result) is handed to np.linalg.lstsq, which raises or returns as before.

    Returns
    -------
    tuple
        (the solution, shape (n,); the block's singular values, descending, shape (n,)).
    """
    if _GUFUNC is not None:
        with np.errstate(invalid='ignore'):
            solution, _, _, sigma = _GUFUNC(block, rhs[:, np.newaxis], DEPENDENT_ROWS_RCOND,
                                            signature='ddd->ddid')
        solution = solution[:, 0]
        if np.isfinite(solution).all():
            return solution, sigma
    solution, _, _, sigma = np.linalg.lstsq(block, rhs, rcond=DEPENDENT_ROWS_RCOND)
    return solution, sigma


def _smallest_kept(sigma):
    """The smallest singular value that lstsq's cut may keep (a margin for round-off), or
    None when it keeps none."""
    kept = sigma[sigma > 0.99 * DEPENDENT_ROWS_RCOND * sigma[0]]
    return kept[-1] if kept.size else None


def _negligible(block, rhs, smallest, tolerance, floor):
    """True if lstsq(block, rhs) is sure to be a step of at most floor with a residual of
    at most tolerance, i.e. the active-set iteration would find itself at the minimum.

    ``smallest`` is the smallest kept singular value of an earlier lstsq of this block,
    which lstsq recomputes identically, so the solution's 2-norm is at most
    |rhs|_2/smallest to round-off of relative order n*eps, and the residual's entries at
    most |rhs|_inf + |block|_inf*|solution|_inf; both bounds are taken twice over.
    """
    largest = np.abs(rhs).max()
    step = 2.0 * np.sqrt(rhs.size) * largest / smallest
    residual = 2.0 * (largest + np.abs(block).sum(axis=1).max() * step)
    return bool(step <= floor and residual <= tolerance)


if not _gufunc_agrees():
    _GUFUNC = None


def friction_torques(coupling, offset, limit, start, fixed):
    """The friction torques of the dual arm's stick/slip: min 1/2*f'*P*f + f'*c, |f| <= F.

    A primal active-set method for this convex, bound-constrained quadratic programme
    (P positive semi-definite, singular with the weld); its gradient P*f + c is w+/h, so
    its optimality conditions are the friction law of DualArmPlant._stick_slip. Each
    iteration lowers the objective: no cycling. P's dependent directions (the weld's
    closed chain, statically indeterminate) get the least-squares step, and a torque
    that the objective does not fix stays where it is.

    Parameters
    ----------
    coupling : ndarray, shape (14, 14)
        P, the end acceleration per unit friction torque, 1/(kg·m²).
    offset : ndarray, shape (14,)
        c = w/h + q'' without friction (with the weld's end velocity held at 0),
        rad/s².
    limit : ndarray, shape (14,)
        F >= 0, N·m.
    start : ndarray, shape (14,)
        A feasible start, N·m; its joints at a bound start in the working set.
    fixed : ndarray of bool, shape (14,)
        Joints kept at their start.

    Returns
    -------
    tuple
        (f, ndarray (14,) in N·m; True if the solve converged within FRICTION_ITERATIONS,
        False if it stopped there with the last iterate).
    """
    torque = start.copy()
    bound = fixed | (np.abs(torque) >= limit)
    releasable = ~fixed & (limit != 0.0)
    lower = -limit
    scale = 1.0 + np.max(np.abs(offset))
    tolerance = FRICTION_TOLERANCE * scale
    floor = FRICTION_STEP_FLOOR * (1.0 + np.max(limit))
    gradient = None                  # P*f + c, kept while f does not change
    block = None                     # P's free block, kept while the free set does not change
    for _ in range(FRICTION_ITERATIONS):
        if gradient is None:
            gradient = coupling @ torque + offset
        index = (~bound).nonzero()[0]
        settled = True               # at the working set's minimum
        if index.size:
            if block is None:
                block = coupling[index[:, np.newaxis], index]
                smallest = None
            rhs = -gradient[index]
            # After a full step the same block's lstsq gives round-off: skipped when
            # its outcome (at the minimum) is certain, the same path as solving it.
            if smallest is None or not _negligible(block, rhs, smallest, tolerance, floor):
                solution, sigma = _lstsq(block, rhs)
                smallest = _smallest_kept(sigma)
                residual = rhs - block @ solution
                ray = np.abs(residual).max() > tolerance
                if ray:
                    solution = residual      # a descent ray along P's null space
                settled = not ray and np.abs(solution).max() <= floor
        if settled:
            # At the working set's minimum: release the bound torque whose gradient
            # says the objective falls by moving it inward, if any.
            inward = np.where(bound & releasable, np.sign(torque) * gradient, 0.0)
            k = int(np.argmax(inward))
            if inward[k] <= tolerance:
                return torque, True
            bound[k] = False
            block = None
            continue
        step = np.zeros_like(torque)
        step[index] = solution
        # Longest step within the bounds (all of it unless a ray or a bound blocks).
        room = np.full(torque.shape, np.inf)
        up = step > 0.0
        down = step < 0.0
        room[up] = (limit[up] - torque[up]) / step[up]
        room[down] = (lower[down] - torque[down]) / step[down]
        k = int(np.argmin(room))
        if ray or room[k] < 1.0:
            alpha = max(room[k], 0.0)
            torque = np.clip(torque + alpha * step, lower, limit)
            torque[k] = limit[k] * np.sign(step[k])
            bound[k] = True
            block = None
        else:
            torque = torque + step
        gradient = None
    return torque, False
