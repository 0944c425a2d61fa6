"""The output policy (``stzlab.data.output``, through ``data.writers``): a replaced file keeps its mode, links are written through, staged writes appear together or not at all, a signal during a write removes the temporary file (issue 11)."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import pandas as pd
import pytest

from stzlab.data import writers

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


# --- the output policy ---------------------------------------------------------------------------
def test_a_replaced_file_keeps_its_mode(tmp_path):
    """Issue 11: a replaced file keeps its mode."""
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    out.chmod(0o640)
    writers.write(pd.DataFrame({"time": [0.0, 1.0]}), out)
    assert out.stat().st_mode & 0o777 == 0o640 and out.read_text().startswith("time")


def test_a_symlinked_output_is_written_through(tmp_path):
    """Issue 11: a symlinked output is written through."""
    target, link = tmp_path / "data.csv", tmp_path / "link.csv"
    target.write_text("old\n")
    link.symlink_to(target)
    writers.write(pd.DataFrame({"time": [0.0]}), link)
    assert link.is_symlink() and target.read_text().startswith("time")


def test_staged_writes_appear_together_or_not_at_all(tmp_path):
    """Issue 11: staged writes appear together or not at all."""
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    with pytest.raises(RuntimeError):
        with writers.staged():
            writers.write_text("new a", a)
            writers.write_text("new b", b)
            assert a.read_text() == "old a" and not b.exists()  # held until the block ends
            raise RuntimeError("late failure")
    assert a.read_text() == "old a" and not b.exists() and sorted(os.listdir(tmp_path)) == ["a.txt"]
    with writers.staged():
        writers.write_text("new a", a)
        writers.write_text("new b", b)
    assert a.read_text() == "new a" and b.read_text() == "new b" and sorted(os.listdir(tmp_path)) == ["a.txt", "b.txt"]


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, -signal.SIGTERM), (signal.SIGINT, -signal.SIGINT)])
def test_a_signal_during_a_write_removes_the_temporary_file(tmp_path, sig, status):
    """Issue 11: a signal during a write removes the temporary file."""
    out = tmp_path / "out.csv"
    out.write_text("precious\n")
    script = textwrap.dedent(f"""
        import time
        from stzlab.data import writers
        with writers.atomic_output({str(out)!r}) as tmp:
            open(tmp, "w").write("partial")
            print("ready", flush=True)
            time.sleep(60)
    """)
    proc = subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": ROOT},
    )
    assert proc.stdout.readline().strip() == "ready"
    assert len(os.listdir(tmp_path)) == 2  # the target and the temporary file
    proc.send_signal(sig)
    deadline = time.time() + 20
    while proc.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert proc.wait(5) == status
    assert os.listdir(tmp_path) == ["out.csv"] and out.read_text() == "precious\n"
