"""Sample clock shared by the plant, the nodes and the offline runner.

Times are kept as integer nanoseconds so that a stamp sent over ROS and the offline
runner's time are bit-identical; the float time of sample k is always ``k_ns * 1e-9``.
"""

NS_PER_S = 1_000_000_000


def period_to_ns(sample_period):
    """Convert a sample period in s to integer ns, refusing periods that are not whole ns.

    Parameters
    ----------
    sample_period : float
        Sample period Ts in s, > 0.

    Returns
    -------
    int
        Ts in ns.
    """
    period_ns = int(round(sample_period * NS_PER_S))
    if period_ns <= 0 or abs(period_ns - sample_period * NS_PER_S) > 1e-3:
        raise ValueError(
            f'sample_period {sample_period!r} s is not a positive whole number of ns')
    return period_ns


def sample_time_ns(k, period_ns):
    """Return the stamp of sample k in ns (t_k = k*Ts)."""
    return k * period_ns


def ns_to_s(t_ns):
    """Return a stamp in ns as float seconds, the one conversion used everywhere."""
    return t_ns * 1e-9
