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
the output policy's renames that belong together). Standard library only at import.
"""

import contextlib
import hashlib
import os
import pathlib
import signal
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
