"""Parallel maps over local worker processes or a dask.distributed cluster, with workers that
never outlive their parent: the one pool of sweeps, calibration stages and the STZ fit's
global stage. Standard library only (dask imported when a scheduler is given)."""

import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed


def worker_pool(jobs=None):
    """A ProcessPoolExecutor of ``jobs`` local workers (default: all cores) that never
    outlive this process (see :func:`_worker_start`)."""
    return ProcessPoolExecutor(max_workers=jobs or os.cpu_count(), initializer=_worker_start)


def _worker_start():
    """Set up one pool worker. Ctrl-C at a terminal reaches the whole process group: the
    worker ignores SIGINT (its parent stops the pool; no traceback from every worker) and
    takes SIGTERM's default action. On Linux it is sent SIGTERM when its parent dies
    (``prctl(PR_SET_PDEATHSIG)``), so a parent killed even by SIGKILL leaves no orphan;
    a worker whose parent is already gone leaves at once."""
    import multiprocessing

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, int(signal.SIGTERM), 0, 0, 0)
    parent = multiprocessing.parent_process()
    if parent is not None and os.getppid() != parent.pid:
        os._exit(1)


def parallel_map(func, items, jobs=None, scheduler=None, pool=None):
    """Yield (index, func(item)) for every item as they complete: on a dask.distributed
    cluster when ``scheduler`` is given (an address or a distributed.Client), else on
    ``pool`` (an open ProcessPoolExecutor, kept warm across calls; used even for one item:
    the caller runs several maps side by side, as calibration's local searches do) or on
    ``jobs`` new local worker processes (default: all cores; 1 = in this process)."""
    items = list(items)
    if pool is not None and scheduler is None and items:
        futures = {pool.submit(func, item): i for i, item in enumerate(items)}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()
        return
    if scheduler is not None:
        from distributed import Client
        from distributed import as_completed as dask_completed

        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futures = client.map(func, items, pure=False)
            order = {f.key: i for i, f in enumerate(futures)}
            for fut in dask_completed(futures):
                yield order[fut.key], fut.result()
        finally:
            if client is not scheduler:
                client.close()
    elif (jobs or os.cpu_count() or 1) == 1 or len(items) <= 1:
        for i, item in enumerate(items):
            yield i, func(item)
    else:
        with worker_pool(jobs) as pool:
            futures = {pool.submit(func, item): i for i, item in enumerate(items)}
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
