"""Newton's law for the carried box: the wrist forces against the load's mass and motion.

The two wrist force/torque sensors carry the load below them: the box and the two hands
(rigidly welded together). With F_z the sum of the sensors' vertical forces in the world
frame (negative: the load pulls the arms down), Newton's law for the load is::

    F_z(t) = -m * (g + a_z(t))

with m the load's mass and a_z the vertical acceleration of its centre of mass. In the
plants that centre is the box's (the box centre is the flanges' midpoint and each hand's
centre of mass sits on the palm-to-palm axis at the same distance from it), so a_z comes
from the trace's true box position, differentiated twice (:func:`vertical_acceleration`).
The positions are the simulation's own (double precision, no sensor noise): round-off of
about 1e-17 m gives about 1e-11 m/s² through the differences; the method's floor is the
sampling (the force of sample k comes from the plant's last physics step before t_k, the
position differences span several steps), measured on the ideal exp3_box run: every
sample within 0.6 mN of Newton's law.

Two checks, per sample over the evaluation window:

- the residual F_z + m*(g + a_z): what Newton's law does not explain;
- over the holds of the hands' reference (waypoint holds, the load held still), the
  departure of F_z from the weight, F_z + m*g.

m is the mass given, or when none is given the least-squares fit of Newton's law over the
window (``load_mass_fit_kg``, reported either way), which says what load the forces
describe. ROS-free, numpy only.
"""

import numpy as np

# m/s², along -z: the plants' gravity (arm_sim.rigid_body.GRAVITY), not imported so that
# this module needs numpy only.
GRAVITY = 9.81

UNITS = {
    'load_mass_fit_kg': 'kg',
    'wrist_force_z_newton_residual_max_n': 'N',
    'wrist_force_z_newton_residual_rms_n': 'N',
    'wrist_force_z_hold_weight_deviation_max_n': 'N',
}


def vertical_acceleration(time, height):
    """The vertical acceleration at each sample's force, from heights sampled uniformly.

    The mean of the second differences centred at k - 1 and k,
    (z[k+1] - z[k] - z[k-1] + z[k-2]) / (2*T²): the force of sample k comes from the last
    physics step before t_k, and of the differences tried this one fits Newton's law best
    on the ideal plant (largest residual 0.56 mN, against 1.6 mN for the second difference
    centred at k).

    Parameters
    ----------
    time : ndarray, shape (K,)
        t_k in s, uniformly spaced (the median spacing is taken as T).
    height : ndarray, shape (K,)
        z_k in m.

    Returns
    -------
    ndarray, shape (K,)
        a_z in m/s²; NaN at the first two samples and the last, where it is not defined.
    """
    time = np.asarray(time, float)
    z = np.asarray(height, float)
    result = np.full(z.shape, np.nan)
    if z.size < 4:
        return result
    period = float(np.median(np.diff(time)))
    result[2:-1] = (z[3:] - z[2:-1] - z[1:-2] + z[:-3]) / (2.0 * period * period)
    return result


def load_force_metrics(trace, mask, load_mass=None, gravity=GRAVITY):
    """Newton's law for the carried load over the window, per sample.

    Parameters
    ----------
    trace : absmc_experiment.metrics.Trace
        With ``wrist_wrench`` (K, 2, 6) in N and N·m, world frame, and ``box_pose``
        (K, 7), position in m; ``ee_reference`` (K, 2, 3) in m for the holds.
    mask : ndarray of bool, shape (K,)
        The evaluation window's samples.
    load_mass : float, optional
        m in kg (box and hands); default: the least-squares fit over the window.
    gravity : float
        g in m/s².

    Returns
    -------
    dict
        ``load_mass_fit_kg`` (the fit, kg), ``wrist_force_z_newton_residual_max_n`` and
        ``_rms_n`` (largest and RMS |F_z + m*(g + a_z)|, N), and
        ``wrist_force_z_hold_weight_deviation_max_n`` (largest |F_z + m*g| over the
        samples of the window inside a hold of the hands' reference, N; None without
        holds). All None when the window holds fewer than two samples with a defined
        acceleration.
    """
    result = dict.fromkeys(UNITS)
    force = np.asarray(trace.wrist_wrench, float)[:, :, 2].sum(axis=1)
    acceleration = vertical_acceleration(trace.time, np.asarray(trace.box_pose, float)[:, 2])
    valid = np.asarray(mask, bool) & np.isfinite(acceleration)
    if np.count_nonzero(valid) < 2:
        return result
    load = gravity + acceleration[valid]
    # least squares of F_z = -m*(g + a_z) in m
    fit = float(-np.dot(force[valid], load) / np.dot(load, load))
    mass = fit if load_mass is None else float(load_mass)
    residual = np.abs(force[valid] + mass * load)
    result['load_mass_fit_kg'] = fit
    result['wrist_force_z_newton_residual_max_n'] = float(residual.max())
    result['wrist_force_z_newton_residual_rms_n'] = float(np.sqrt(np.mean(residual ** 2)))
    held = hold_samples(trace) & np.asarray(mask, bool)
    if held.any():
        result['wrist_force_z_hold_weight_deviation_max_n'] = float(
            np.max(np.abs(force[held] + mass * gravity)))
    return result


def hold_samples(trace):
    """Samples inside a hold of the hands' reference (metrics.reference_holds' spans)."""
    time = np.asarray(trace.time, float)
    if trace.ee_reference is None:
        return np.zeros(time.shape, bool)
    from absmc_experiment.metrics import reference_holds    # metrics imports this module
    held = np.zeros(time.shape, bool)
    for start, end in reference_holds(time, trace.ee_reference):
        held |= (time >= start - 1e-12) & (time <= end + 1e-12)
    return held
