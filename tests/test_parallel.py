"""stzlab.parallel: a map given an open pool runs there, even for a single item (the
calibration's side-by-side local searches each submit one evaluation at a time)."""

import os

from stzlab.parallel import parallel_map, worker_pool


def _pid(_):
    return os.getpid()


def test_a_single_item_given_a_pool_runs_in_a_worker():
    with worker_pool(1) as pool:
        [(index, pid)] = list(parallel_map(_pid, [0], jobs=1, pool=pool))
    assert index == 0 and pid != os.getpid()


def test_without_a_pool_one_job_runs_in_this_process():
    assert [pid for _, pid in parallel_map(_pid, [0, 1], jobs=1)] == [os.getpid()] * 2
