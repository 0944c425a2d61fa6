"""Absurd samples of a record: a stress sample so far outside the rest of the record (a 1e3
MPa sample in a 5 MPa record) that no glitch test can place it, so the detector refuses the
record with its row (``store.check_rows``). Units: MPa."""

from . import _kernels
from .signal import percentile_pair

ABSURD_SPANS = 10.0  # a sample beyond 10 record spans outside the record is refused


def absurd_limits(tau):
    """(lo, hi, limit) [MPa]: the 0.1-99.9 percentile span of tau (numpy's percentiles) and
    10 x that span. A sample more than ``limit`` outside [lo, hi] is absurdly far from the
    rest of the record (a 1e3 MPa sample in a 5 MPa record), which no glitch test can
    place: the detector refuses it (``store.check_rows``)."""
    lo, hi = percentile_pair(tau, 0.1, 99.9)
    span = max(hi - lo, 1e-9 * max(abs(lo), abs(hi), 1.0))
    return float(lo), float(hi), ABSURD_SPANS * span


def absurd_bounds(limits):
    """(low, high) [MPa]: a sample below low or above high is absurd (``absurd_limits``)."""
    lo, hi, limit = limits
    return lo - limit, hi + limit


def absurd_rows(tau, limits):
    """(first index, count) of the samples of tau beyond ``limits`` (absurd_limits);
    (-1, 0) when there is none."""
    first, count = _kernels.outside(_kernels.readonly(tau), *absurd_bounds(limits))
    return int(first), int(count)
