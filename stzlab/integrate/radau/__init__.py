"""The compiled Radau IIA integrator (numba, cached on disk).

``core`` (the step loop :func:`~.core.radau5`), ``steps`` (the pieces of one step),
``linalg`` (tiny LU), ``constants`` (status codes, coefficients), ``dispatch`` (model id ->
compiled kernels), ``segment`` (one loading segment as a backend of
:mod:`stzlab.integrate.backends`) and ``jitcache`` (drops the on-disk cache when a source
feeding it changed; run here, at import, before anything is compiled or loaded).
"""

from . import core, dispatch, jitcache, linalg, segment, steps

jitcache.ensure_fresh(jitcache.cached_dispatchers(core, dispatch, linalg, segment, steps))
