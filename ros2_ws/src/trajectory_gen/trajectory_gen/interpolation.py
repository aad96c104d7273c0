"""Interpolation numerics of the joint references: finite differences, septic Hermite.

Used by :class:`trajectory_gen.cartesian.CartesianTrajectory`: :func:`derivatives` gives
q', q'', q''' at the knots of a motion between two rests, :data:`HERMITE_INVERSE` and
:data:`FALLING` build and evaluate the piecewise septic Hermite interpolant through them.
"""

import functools
import math

import numpy as np

STENCIL = 9                 # points of the finite-difference stencils for q', q'', q'''


@functools.lru_cache(maxsize=None)
def difference_weights(offsets, order):
    """Weights w, sum_i w_i f(x + offsets_i*h) = h^order f^(order)(x) + O(h^len(offsets)).

    Exact for polynomials of degree len(offsets) - 1; offsets a tuple of integers.
    """
    offsets = np.asarray(offsets, dtype=float)
    n = offsets.size
    vandermonde = offsets[None, :] ** np.arange(n)[:, None]
    rhs = np.zeros(n)
    rhs[order] = math.factorial(order)
    return np.linalg.solve(vandermonde, rhs)


def derivatives(values, spacing):
    """First three derivatives at every node of a uniformly sampled motion.

    Parameters
    ----------
    values : ndarray, shape (m + 1, k)
        Samples at t_0 + j*spacing; the motion is at rest at both ends.
    spacing : float
        In s.

    Returns
    -------
    ndarray, shape (3, m + 1, k)
        Central (near the ends: one-sided) 9-point differences inside, exact zeros at the
        end nodes.
    """
    m = len(values) - 1
    width = min(STENCIL, m + 1)
    out = np.zeros((3,) + values.shape)
    for j in range(1, m):
        start = min(max(j - width // 2, 0), m + 1 - width)
        window = values[start:start + width]
        offsets = tuple(range(start - j, start + width - j))
        for order in (1, 2, 3):
            out[order - 1, j] = (difference_weights(offsets, order) @ window
                                 / spacing ** order)
    return out


# Septic Hermite basis: coefficients c (u^0..u^7) on [0, 1] from the scaled end values
# (f, f', f'', f''') at u = 0 and u = 1.
def _hermite_matrix():
    matrix = np.zeros((8, 8))
    for end, u in ((0, 0.0), (1, 1.0)):
        for m in range(4):
            for k in range(m, 8):
                matrix[4 * end + m, k] = (math.factorial(k) / math.factorial(k - m)
                                          * u ** (k - m))
    return np.linalg.inv(matrix)


HERMITE_INVERSE = _hermite_matrix()
# derivative m of u^k is FALLING[m, k] * u^(k - m)
FALLING = np.array([[math.factorial(k) / math.factorial(k - m) if k >= m else 0.0
                     for k in range(8)] for m in range(4)])
