"""What both fits of ``stzlab fit`` share: the START:END option, the evaluation budget,
and the not-converged message."""

import math

from ..errors import FitError


def check_budget(max_nfev):
    if max_nfev is not None and max_nfev < 1:
        raise FitError(f"--max-nfev {max_nfev}: the evaluation budget must be >= 1")


def unconverged(what, nfev, message):
    """The one message (exit 2, nothing written) of a fit that did not converge, for every model."""
    return f"{what} did not converge after {nfev} evaluations ({message}); raise --max-nfev or start closer"


def fit_range(text, kind, option):
    start, sep, end = (text or "").partition(":")
    if not sep:
        raise FitError(f"{option} {text!r}: expected START:END, e.g. {option} 1000:5000")
    try:
        lo, hi = (None if not s.strip() else kind(s) for s in (start, end))
    except ValueError:
        raise FitError(f"{option} {text!r}: START and END must be {'integers' if kind is int else 'numbers'}") from None
    if any(v is not None and not math.isfinite(v) for v in (lo, hi)):
        raise FitError(f"{option} {text!r}: START and END must be finite")
    if lo is not None and hi is not None and not lo < hi:
        raise FitError(f"{option} {text}: the range is {'empty' if lo == hi else 'reversed'}; give START < END")
    return lo, hi
