"""The compiled Radau IIA integrator (numba, cached on disk).

``core`` (the step loop :func:`~.core.radau5`), ``interface`` (its Options, argument check and
Result), ``steps`` (the pieces of one step),
``linalg`` (tiny LU), ``constants`` (status codes, coefficients), ``dispatch`` (model id ->
compiled kernels) and ``segment`` (one loading segment as a backend of
:mod:`stzlab.integrate.backends`). :func:`source_files` lists every file that feeds the
compiled code (this package, ``integrate/contract.py``'s status codes and ``stzlab/model``): :func:`stzlab.jitcache.ensure_fresh`
runs here, at import, before anything is compiled or loaded, and drops the on-disk cache
when one of them changed.
"""

import pathlib

from ... import jitcache
from . import core, dispatch, interface, linalg, segment, steps

HERE = pathlib.Path(__file__).resolve().parent


def source_files():
    """Source files whose code is compiled into the cached functions of this package."""
    return (
        sorted(HERE.glob("*.py"))
        + [HERE.parent / "contract.py"]  # contract: the Status codes
        + sorted((HERE.parents[1] / "model").glob("*.py"))
    )


jitcache.ensure_fresh(jitcache.cached_dispatchers(core, dispatch, interface, linalg, segment, steps), source_files())
