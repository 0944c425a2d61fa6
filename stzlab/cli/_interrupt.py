"""Ctrl-C and SIGTERM for the ``stzlab`` process: exit 130 / 143 at once, cleanly.

Python's default turns SIGINT into a KeyboardInterrupt raised wherever the main thread
happens to be. Raised during the imports it prints a long traceback; raised in Python code
that compiled code calls back into it can crash the process (numba boxes a returned named
tuple by calling Python code and does not check it for an error: signal 11). The handler
installed here never raises. It stops the process's children (pool workers, notebook
kernels), removes its temporary files and staged outputs (they were never renamed over
anything, so every existing file stays as it was), prints one line and leaves with
``os._exit(128 + signal number)``: 130 for SIGINT, 143 for SIGTERM. A signal that arrives
while compiled code runs is handled when that call returns. Standard library only, so
that it can be installed before the heavy imports.
"""

import os
import signal
import sys

SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: seconds the children get to exit on SIGTERM before they are killed
CHILD_GRACE = 2.0

_state = {"owner": None, "command": ""}


def install():
    """Handle SIGINT and SIGTERM in this process with :func:`_on_signal` (main thread only).
    A signal the parent ignores (``nohup``, a background job) stays ignored."""
    _state["owner"] = os.getpid()
    for sig in SIGNALS:
        if signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, _on_signal)


def set_command(name):
    """Name the running sub-command in the 'interrupted' line."""
    _state["command"] = name or ""


def _on_signal(signum, frame):
    if os.getpid() != _state["owner"]:  # a forked child that kept the handler: just leave
        os._exit(128 + signum)
    for sig in SIGNALS:  # a second Ctrl-C must not interrupt the cleanup
        signal.signal(sig, signal.SIG_IGN)
    try:
        stop_children()
        writers = sys.modules.get("stzlab.data.writers")
        if writers is not None:
            writers.remove_temporaries()
        name = f"stzlab {_state['command']}".strip()
        what = "interrupted" if signum == signal.SIGINT else "terminated"
        os.write(2, f"{name}: {what}\n".encode())
    except BaseException:  # noqa: BLE001 - leaving is all that is left to do
        pass
    finally:
        os._exit(128 + signum)


_on_signal.removes_temporaries = True  # stzlab.data.writers hands it the signal before its own cleanup


def stop_children(grace=CHILD_GRACE):
    """Terminate every descendant of this process (SIGTERM, then SIGKILL after ``grace``
    seconds for those still alive)."""
    try:
        import psutil
    except ImportError:  # pragma: no cover - psutil comes with ipykernel
        import multiprocessing

        for child in multiprocessing.active_children():
            child.terminate()
        return
    try:
        children = psutil.Process().children(recursive=True)
    except psutil.Error:
        return
    for child in children:
        try:
            child.terminate()
        except psutil.Error:
            pass
    _, alive = psutil.wait_procs(children, timeout=grace)
    for child in alive:
        try:
            child.kill()
        except psutil.Error:
            pass
