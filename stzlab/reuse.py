"""Per-thread float64 arrays reused from one window of a long record to the next.

A long record is read and scanned window after window (``events.stream``). The kernel
faults in and zeroes a fresh window-sized array page by page on first touch: a tenth to a
quarter of ``stzlab events``' CPU on a 36 M-row record when each window is new. :func:`take`
hands out an array a thread used before, but only when its reference count shows that
nothing holds it any more (every numpy view of an array holds a reference to it), so no
caller ever sees its values change under it. Standard library and numpy only.

The CLI also keeps glibc's freed heap (``cli._keep_freed_memory``) for numpy's and numba's
other temporaries. That does not reach pyarrow, which decodes into its own memory pool, and
a scan thread's window-sized arrays still faulted anew with it (the running integral took
5x its in-cache time before it was kept here).
"""

import sys
import threading

import numpy as np

MIN_ROWS = 1 << 18  # shorter arrays are cheap to allocate: not kept
MAX_ROWS = 1 << 24  # longer ones are not kept (a whole long column read once)
SLACK = 1.25  # a new array has room for a window a quarter longer


class _Kept(threading.local):
    def __init__(self):
        self.arrays = {}  # role -> [array, ...]


_KEPT = _Kept()


def _references(arrays):
    """sys.getrefcount of each array as :func:`take` sees it (the same loop)."""
    return [sys.getrefcount(array) for array in arrays]


def _free_count():
    """The reference count :func:`take` sees for an array nothing else holds, measured on
    this interpreter (CPython does not promise counts across versions); None when an array
    held elsewhere would not count higher (then nothing is reused)."""
    probe = [np.empty(1), np.empty(1)]
    held = probe[1]
    free, busy = _references(probe)
    del held
    return free if busy > free else None


FREE = _free_count()


def kept(rows):
    """Arrays of ``rows`` rows are kept and reused (MIN_ROWS <= rows <= MAX_ROWS, on an
    interpreter whose reference counts tell a free array from a held one)."""
    return FREE is not None and MIN_ROWS <= rows <= MAX_ROWS


def take(role, rows):
    """A float64 array of ``rows`` rows for ``role`` (a name: one array per role and
    thread is kept), its values undefined: one this thread used before when nothing else
    holds it, else a new one (kept for next time when :func:`kept`)."""
    if not kept(rows):
        return np.empty(rows)
    arrays = _KEPT.arrays.setdefault(role, [])
    for array, count in zip(arrays, _references(arrays)):
        if count == FREE and array.size >= rows:
            return array[:rows]
    arrays[:] = [a for a, count in zip(arrays, _references(arrays)) if count > FREE][:1]  # one held, at most
    arrays.append(np.empty(int(rows * SLACK)))
    return arrays[-1][:rows]


def release():
    """Drop this thread's kept arrays (their memory goes once nothing else holds them): what
    a caller that scanned on its own thread does when done, so that up to a few hundred MB do
    not stay with it (a scan thread's go with the thread)."""
    _KEPT.arrays.clear()
