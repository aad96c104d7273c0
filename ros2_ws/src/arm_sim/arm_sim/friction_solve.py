"""The dual arm's friction solve: a bound-constrained convex quadratic programme.

Pure numpy, no PyBullet: :class:`arm_sim.dual_arm_plant.DualArmPlant` builds P and c from
its closed-chain dynamics at every physics step and takes the friction torques this returns
(the law and its derivation: that class's ``_stick_slip`` and docs/robot.md).
"""

import numpy as np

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
    scale = 1.0 + np.max(np.abs(offset))
    tolerance = FRICTION_TOLERANCE * scale
    for _ in range(FRICTION_ITERATIONS):
        gradient = coupling @ torque + offset
        free = ~bound
        step = np.zeros_like(torque)
        if free.any():
            block = coupling[np.ix_(free, free)]
            solution = np.linalg.lstsq(block, -gradient[free],
                                       rcond=DEPENDENT_ROWS_RCOND)[0]
            residual = -gradient[free] - block @ solution
            if np.max(np.abs(residual)) > tolerance:
                solution = residual          # a descent ray along P's null space
                ray = True
            else:
                ray = False
            step[free] = solution
        if not free.any() or (not ray and np.max(np.abs(step)) <= FRICTION_STEP_FLOOR
                              * (1.0 + np.max(limit))):
            # At the working set's minimum: release the bound torque whose gradient
            # says the objective falls by moving it inward, if any.
            inward = np.where(bound & ~fixed, np.sign(torque) * gradient, 0.0)
            inward[limit == 0.0] = 0.0
            k = int(np.argmax(inward))
            if inward[k] <= tolerance:
                return torque, True
            bound[k] = False
            continue
        # Longest step within the bounds (all of it unless a ray or a bound blocks).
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
