"""Keep numba's on-disk cache of the fast path consistent with its source files.

numba's ``cache=True`` invalidates a cached function only when *its own* source file
changes; code inlined from other files (the model kernels called by ``_radau.radau5``)
is not tracked, so an edited kernel would silently keep running the old machine code.
:func:`ensure_fresh` hashes every source file that feeds the compiled code
(``_radau.py``, ``_kernels.py``, ``model/*.py``), compares the hash with a stamp kept next
to numba's cache (``stzlab/__pycache__``) and, when they differ, deletes the cached
``*.nbi`` / ``*.nbc`` files of those modules before numba gets a chance to load them.
It is called once, at import of ``stzlab._radau``.
"""

import hashlib
import os
import pathlib

PKG = pathlib.Path(__file__).resolve().parent
STAMP_NAME = "_jit_sources.sha256"
CACHED_MODULES = ("_radau", "_kernels", "_fast")


def source_files(pkg=PKG):
    """Source files whose compiled code numba caches under ``_radau`` / ``_kernels``."""
    files = [pkg / "_radau.py", pkg / "_kernels.py", pkg / "_fast.py"]
    files += sorted((pkg / "model").glob("*.py"))
    return [f for f in files if f.is_file()]


def source_hash(pkg=PKG):
    """SHA-256 over the names and bytes of :func:`source_files`."""
    h = hashlib.sha256()
    for f in source_files(pkg):
        h.update(f.name.encode())
        h.update(b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def cache_dirs(pkg=PKG):
    """Directories where numba may keep the cache of this package's modules."""
    dirs = [pkg / "__pycache__"]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        dirs += [p for p in pathlib.Path(user).rglob("*") if p.is_dir() and p.name == pkg.name]
    return dirs


def stale_files(dirs):
    """numba index/data files of the cached modules in ``dirs``."""
    out = []
    for d in dirs:
        for mod in CACHED_MODULES:
            for ext in ("nbi", "nbc"):
                out += d.glob(f"{mod}.*.{ext}")
    return out


def ensure_fresh(pkg=PKG):
    """Delete numba cache files of the fast path if any source file changed since the stamp.

    Returns the number of files deleted (0 when the cache is fresh). Never raises for
    file-system problems (read-only install, concurrent deletion): the worst outcome is
    a recompilation.
    """
    digest = source_hash(pkg)
    cache = pkg / "__pycache__"
    stamp = cache / STAMP_NAME
    try:
        if stamp.read_text().strip() == digest:
            return 0
    except OSError:
        pass
    removed = 0
    for f in stale_files(cache_dirs(pkg)):
        try:
            f.unlink()
            removed += 1
        except OSError:
            pass
    try:
        cache.mkdir(exist_ok=True)
        tmp = cache / f"{STAMP_NAME}.{os.getpid()}.tmp"
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)
    except OSError:
        pass
    return removed
