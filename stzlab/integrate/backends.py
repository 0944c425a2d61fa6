"""The registry of integrator backends, like scipy's ``METHODS`` of ``OdeSolver`` classes.

A backend integrates one loading segment::

    backend(spec, th, t0, t1, y0, rtol, t_out, max_steps) -> SegmentResult

spec: the model's ``ModelSpec``; th: its packed parameter vector for the segment; t0, t1 [s]:
the segment; y0: the state at t0; rtol: relative tolerance (atol = rtol * spec.atol_scale);
t_out: output times [s] inside the segment, or None for output at every accepted step;
max_steps: the work limit. :func:`stzlab.integrate.simulate` chains the segments.
"""

from ..errors import ParameterError
from . import scipy_backend
from .radau import segment as radau_segment

#: method name -> backend; "radau5" is the compiled Radau IIA (numba), the others scipy's
METHODS = {"radau5": radau_segment.integrate_segment}
METHODS.update({name: scipy_backend.backend(name) for name in scipy_backend.METHODS})
#: the compiled backend: ~200x faster than scipy's Radau at equal error (reports/work_precision.md)
DEFAULT_METHOD = "radau5"


def backend(method):
    """The backend registered as ``method`` (None: :data:`DEFAULT_METHOD`)."""
    method = DEFAULT_METHOD if method is None else method
    try:
        return METHODS[method]
    except (KeyError, TypeError):
        raise ParameterError(f"unknown method {method!r}; use one of {', '.join(METHODS)}") from None
