"""``stzlab.reuse``: a window-sized array is handed out again only when nothing holds it,
and then it is the same memory (the point: no fresh pages per window)."""

import threading

import numpy as np
import pytest

from stzlab import reuse

ROWS = reuse.MIN_ROWS + 1000


def test_an_array_nobody_holds_is_the_same_memory_next_time():
    first = reuse.take("test same", ROWS)
    address = first.__array_interface__["data"][0]
    del first
    again = reuse.take("test same", ROWS - 10)
    assert again.__array_interface__["data"][0] == address and again.size == ROWS - 10


@pytest.mark.parametrize("hold", ["array", "view", "slice"])
def test_an_array_still_held_is_never_handed_out_again(hold):
    first = reuse.take("test held", ROWS)
    first[:] = 7.0
    kept = {"array": first, "view": first.view(), "slice": first[10:20]}[hold]
    del first
    other = reuse.take("test held", ROWS)
    other[:] = -1.0
    assert not np.shares_memory(kept, other)
    assert (kept == 7.0).all()


def test_a_longer_request_than_the_kept_array_gets_a_new_one():
    small = reuse.take("test longer", ROWS)
    address = small.__array_interface__["data"][0]
    del small
    big = reuse.take("test longer", int(ROWS * reuse.SLACK) + 1)
    assert big.size == int(ROWS * reuse.SLACK) + 1 and big.__array_interface__["data"][0] != address


@pytest.mark.parametrize("rows", [reuse.MIN_ROWS - 1, reuse.MAX_ROWS + 1])
def test_short_and_very_long_arrays_are_not_kept(rows):
    assert not reuse.kept(rows)
    first = reuse.take("test unkept", rows)
    assert first.size == rows
    del first  # free: a kept array would be handed out again, as a view of it
    second = reuse.take("test unkept", rows)
    assert second.base is None and second.size == rows  # an array of its own, not a kept one's view


def test_the_limits_are_kept():
    assert reuse.kept(reuse.MIN_ROWS) and reuse.kept(reuse.MAX_ROWS)


def test_each_thread_has_its_own_arrays():
    mine = reuse.take("test thread", ROWS)
    address = mine.__array_interface__["data"][0]
    del mine
    theirs = []
    worker = threading.Thread(
        target=lambda: theirs.append(reuse.take("test thread", ROWS).__array_interface__["data"][0])
    )
    worker.start()
    worker.join()
    assert theirs[0] != address
    assert reuse.take("test thread", ROWS).__array_interface__["data"][0] == address


def test_release_drops_this_threads_arrays():
    first = reuse.take("test release", ROWS)
    del first
    assert "test release" in reuse._KEPT.arrays
    reuse.release()
    assert "test release" not in reuse._KEPT.arrays


def test_a_scan_on_the_calling_thread_keeps_no_arrays_after_it():
    from stzlab.events import stream

    def scan(k):
        window = reuse.take("test scan", ROWS)
        window[:] = k
        return float(window[0])

    assert stream.fan_out(scan, range(3), workers=1) == [0.0, 1.0, 2.0]
    assert "test scan" not in reuse._KEPT.arrays
