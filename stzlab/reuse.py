"""Per-thread float64 arrays reused from one window of a long record to the next.

A long record is read and scanned window after window (``events.stream``). A fresh
window-sized array is faulted in and zeroed page by page by the kernel on first touch,
which cost up to a quarter of ``stzlab events``' CPU on a 36 M-row record. :func:`take`
hands out an array a thread used before, but only when its reference count shows that
nothing holds it any more (every numpy view of an array holds a reference to it), so no
caller ever sees its values change under it. Standard library and numpy only.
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


def kept(rows):
    """Arrays of ``rows`` rows are kept and reused (MIN_ROWS <= rows <= MAX_ROWS)."""
    return MIN_ROWS <= rows <= MAX_ROWS


def take(role, rows):
    """A float64 array of ``rows`` rows for ``role`` (a name: one array per role and
    thread is kept), its values undefined: one this thread used before when nothing else
    holds it, else a new one (kept for next time when :func:`kept`)."""
    if not kept(rows):
        return np.empty(rows)
    arrays = _KEPT.arrays.setdefault(role, [])
    for array in arrays:
        if sys.getrefcount(array) == 3 and array.size >= rows:  # the list, the loop and the call
            return array[:rows]
    arrays[:] = [a for a in arrays if sys.getrefcount(a) > 3][:1]  # one still held elsewhere, at most
    arrays.append(np.empty(int(rows * SLACK)))
    return arrays[-1][:rows]


def release():
    """Drop this thread's kept arrays (their memory goes once nothing else holds them): what
    a caller that scanned on its own thread does when done, so that up to a few hundred MB do
    not stay with it (a scan thread's go with the thread)."""
    _KEPT.arrays.clear()
