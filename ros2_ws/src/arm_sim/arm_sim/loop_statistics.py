"""Latency statistics of the realtime loop in constant time and memory (ROS-free).

The plant records one state-to-command latency per sample and reports quantiles every
second. Keeping the samples and sorting them stalled the 1 kHz loop for milliseconds each
time; a histogram of fixed bins (as HdrHistogram does, here linear) records in O(1) and
answers quantiles from one cumulative sum, to the bin width.
"""

import numpy as np


class LatencyHistogram:
    """Latencies in ns, binned at ``resolution_ns`` up to ``range_ns``.

    Parameters
    ----------
    resolution_ns : int
        Bin width in ns; quantiles are exact to this width.
    range_ns : int
        Upper end of the bins in ns; longer latencies fall in an overflow bin (counted, and
        the exact maximum is kept).
    """

    def __init__(self, resolution_ns=1000, range_ns=100_000_000):
        if resolution_ns <= 0 or range_ns < resolution_ns:
            raise ValueError(f'resolution_ns {resolution_ns} and range_ns {range_ns}: '
                             'expected 0 < resolution_ns <= range_ns')
        self.resolution_ns = int(resolution_ns)
        self._counts = np.zeros(int(range_ns) // self.resolution_ns + 1, dtype=np.int64)
        self.count = 0
        self.max_ns = None

    def add(self, latency_ns):
        """Record one latency (int ns, >= 0)."""
        latency_ns = max(int(latency_ns), 0)
        index = min(latency_ns // self.resolution_ns, self._counts.size - 1)
        self._counts[index] += 1
        self.count += 1
        if self.max_ns is None or latency_ns > self.max_ns:
            self.max_ns = latency_ns

    def quantile(self, p):
        """The p-quantile (0 <= p <= 1) in ns: the upper edge of the bin that holds it.

        NaN when nothing was recorded; the exact maximum when it falls in the overflow bin.
        """
        if not 0.0 <= p <= 1.0:
            raise ValueError(f'p: expected 0 <= p <= 1, got {p}')
        if self.count == 0:
            return float('nan')
        rank = max(int(np.ceil(p * self.count)), 1)
        index = int(np.searchsorted(np.cumsum(self._counts), rank))
        if index == self._counts.size - 1:
            return float(self.max_ns)
        return float(min((index + 1) * self.resolution_ns, self.max_ns))
