"""Keep numba's on-disk cache of compiled code consistent with every source file it uses.

numba's ``cache=True`` invalidates a cached function only when *its own* source file
changes; code inlined or called from other files (the model kernels reached through the
integrator's dispatch, the helpers a detector kernel shares) is not tracked, so an edited
helper would silently keep running the old machine code. :func:`ensure_fresh` hashes the
source files that feed a package's compiled code, compares the hash with a stamp kept in
each directory where numba caches that package's functions (asked from the dispatchers
themselves, so ``NUMBA_CACHE_DIR`` and numba's user-wide fallback are covered) and, when
they differ, deletes the cached ``*.nbi`` / ``*.nbc`` files of those modules before numba
gets a chance to load them. A package calls it once, at import, before any compiled
function is called (``stzlab.integrate.radau``, ``stzlab.events._kernels``).

:func:`signals_deferred` wraps a call of compiled code so that Ctrl-C cannot crash it (and
the output policy's renames that belong together). :func:`skip_blas_probe` spares a
process that only loads cached kernels numba's import of scipy.linalg. Standard library
only at import.
"""

import contextlib
import hashlib
import importlib.abc
import os
import pathlib
import signal
import sys
import threading

STAMP_NAME = "jit_sources.sha256"


def source_hash(files):
    """SHA-256 over the names and bytes of ``files``."""
    h = hashlib.sha256()
    for f in files:
        h.update(pathlib.Path(f).name.encode())
        h.update(b"\0")
        h.update(pathlib.Path(f).read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def cached_dispatchers(*modules):
    """The numba dispatchers with an on-disk cache defined in ``modules``."""
    from numba.core.dispatcher import Dispatcher  # here: the module itself stays free of numba

    out = {}
    for m in modules:
        for obj in vars(m).values():
            if isinstance(obj, Dispatcher) and obj.__module__ == m.__name__ and obj.stats.cache_path:
                out[id(obj)] = obj
    return list(out.values())


def refresh(cache_dir, stems, digest):
    """Delete the cache files of modules ``stems`` in ``cache_dir`` unless its stamp equals
    ``digest``; then stamp it. Returns the number of files deleted (0 when fresh).

    Never raises for file-system problems (read-only install, concurrent deletion): the worst
    outcome is a recompilation.
    """
    cache_dir = pathlib.Path(cache_dir)
    stamp = cache_dir / STAMP_NAME
    try:
        if stamp.read_text().strip() == digest:
            return 0
    except OSError:
        pass
    removed = 0
    for stem in sorted(stems):
        for f in [*cache_dir.glob(f"{stem}.*.nbi"), *cache_dir.glob(f"{stem}.*.nbc")]:
            try:
                f.unlink()
                removed += 1
            except OSError:
                pass
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        tmp = cache_dir / f"{STAMP_NAME}.{os.getpid()}.tmp"
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)
    except OSError:
        pass
    return removed


def ensure_fresh(dispatchers, files):
    """Drop stale cache files of ``dispatchers`` whose compiled code is fed by the source
    ``files`` (see module doc). Returns the number deleted."""
    digest = source_hash(files)
    stems = {}
    for d in dispatchers:
        stems.setdefault(d.stats.cache_path, set()).add(pathlib.Path(d.py_func.__code__.co_filename).stem)
    return sum(refresh(path, names, digest) for path, names in stems.items())


@contextlib.contextmanager
def signals_deferred(signals=(signal.SIGINT,)):
    """Hold back ``signals`` (default Ctrl-C) that arrive inside the block and deliver them
    when it ends. Around compiled code: numba converts a compiled function's result to
    Python objects by calling Python code and does not check that code for an error, so a
    KeyboardInterrupt raised there (the pending signal is handled at that moment) ended the
    process with signal 11. Around renames that must happen together (the output policy's
    staged writes). Inside the block a signal only records itself; afterwards the handler
    that was in place gets it (the default action is taken by re-sending the signal).
    Main thread only (elsewhere a no-op: Python's signal handlers run in the main thread)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = {sig: signal.signal(sig, lambda signum, frame: caught.append((signum, frame))) for sig in signals}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum, frame in caught[:1]:
            handler = previous[signum]
            if callable(handler):
                handler(signum, frame)
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), signum)


class _NoScipyDuringBlasProbe(importlib.abc.MetaPathFinder):
    """Import finder that refuses scipy while numba's ``numba.np.arraymath`` runs its
    module body (the only time it is consulted for that), and steps aside for good once
    that module is loaded."""

    def find_spec(self, name, path=None, target=None):
        if name == "scipy" or name.startswith("scipy."):
            self._check(name)

    def _check(self, name):
        arraymath = sys.modules.get("numba.np.arraymath")
        if arraymath is not None and not hasattr(arraymath, "_HAVE_BLAS"):
            raise ImportError(f"{name}: not imported for numba's BLAS probe (stzlab.jitcache.skip_blas_probe)")
        if arraymath is not None:
            with contextlib.suppress(ValueError):
                sys.meta_path.remove(self)


def skip_blas_probe():
    """Keep numba's start-up from importing scipy.linalg (0.2-0.3 CPU-s, about a fifth of
    numba's set-up before the first compiled call).

    When numba first loads its target (the first call of any compiled function, also one
    loaded from the cache) it imports ``numba.np.arraymath``, whose module body probes for
    BLAS by importing ``scipy.linalg.cython_blas``; the probe's answer only chooses how
    ``np.convolve``/``np.correlate`` *compiled in this process* take inner products (a
    loop instead of BLAS ``dot``), which no stzlab kernel uses. ``np.dot`` and
    ``np.linalg`` in compiled code ask for scipy themselves when they are compiled, and
    cached machine code calls BLAS through numba's helper, which imports scipy when it
    runs. Does nothing when numba's target is already loaded or scipy.linalg is already
    imported (there is nothing left to save). Idempotent."""
    if "numba.np.arraymath" in sys.modules or "scipy.linalg.cython_blas" in sys.modules:
        return
    if not any(isinstance(f, _NoScipyDuringBlasProbe) for f in sys.meta_path):
        sys.meta_path.insert(0, _NoScipyDuringBlasProbe())


def light_cache_loads(dispatchers):
    """Let ``dispatchers`` load their cached machine code without numba's full target
    refresh (0.1-0.15 CPU-s of serial start-up: importing and registering every typing and
    lowering implementation numba has, which only compiling needs).

    numba's cache refreshes the whole target context before each load; rebuilding cached
    code needs only the runtime's symbols (``rtsys.initialize``) and those the context
    registers when it is made. A compilation (a cache miss) still refreshes everything
    itself (``compiler.compile_extra``), and a light load that fails for any reason is
    redone the ordinary way. For kernels without dicts, sets, hashing or ``parallel=True``
    (whose modules register further symbols at import).

    Nor do these dispatchers scan the installed distributions for numba extensions
    (``numba.core.entrypoints.init_all``, ~0.08 CPU-s: ``importlib.metadata`` reads every
    package's metadata) before a light load: cached machine code needs no extension types.
    A load that misses or fails runs the scan before numba compiles, as numba would have.
    Other dispatchers are untouched. Idempotent."""
    for d in dispatchers:
        cache = getattr(d, "_cache", None)
        if cache is not None and not isinstance(getattr(cache, "load_overload", None), _LightLoad):
            cache.load_overload = _LightLoad(cache)
            d._compilation_chain_init_hook = _extensions_when_compiling


class _LightLoad:
    """``cache.load_overload`` with only the runtime initialised (:func:`light_cache_loads`)."""

    def __init__(self, cache):
        self.cache = cache
        self.ordinary = cache.load_overload

    def __call__(self, sig, target_context):
        from numba.core import entrypoints
        from numba.core.runtime import rtsys

        try:
            rtsys.initialize(target_context)
            loaded = self.cache._load_overload(sig, target_context)
        except Exception:  # noqa: BLE001 (anything numba raises): the ordinary load decides
            loaded = None
        if loaded is not None:
            return loaded
        entrypoints.init_all()  # numba compiles next (or loads the ordinary way): its extensions first
        return self.ordinary(sig, target_context)


def _extensions_when_compiling():
    """A light-loading dispatcher's ``_compilation_chain_init_hook``: numba's extension scan
    waits until a load misses (:class:`_LightLoad`), since cached code needs no extension."""
