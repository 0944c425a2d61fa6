"""An interrupted ``stzlab report`` (SIGINT or SIGTERM once its notebook kernel runs) exits
130 / 143 and leaves nothing in TMPDIR: the scratch directory (``writers.scratch_directory``)
and the kernel's connection file (with its HMAC key, kept in that directory) are removed
after the kernel is stopped, and the output directory is not created."""

import os
import signal
import subprocess
import sys
import time

import psutil
import pytest

from stzlab.testing import synthetic

KERNEL_WAIT = 120.0  # s for the interpreter, the imports and the kernel to start on a busy machine


def _kernel_of(proc):
    """The notebook kernel process started by ``proc``, or None."""
    try:
        children = psutil.Process(proc.pid).children(recursive=True)
    except psutil.Error:
        return None
    for child in children:
        try:
            if any("ipykernel" in part for part in child.cmdline()):
                return child
        except psutil.Error:
            continue
    return None


@pytest.mark.slow
@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_report_leaves_nothing_in_tmpdir(tmp_path, signum, status):
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    rec = tmp_path / "rec.csv"
    synthetic.generate(synthetic.Shape(duration=200.0, rate_hz=50.0)).table.to_csv(rec, index=False)
    env = dict(os.environ, TMPDIR=str(tmpdir))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "stzlab", "report", str(rec), "--no-fit", "--out", str(out)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + KERNEL_WAIT
        kernel = None
        while kernel is None and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            kernel = _kernel_of(proc)
        assert kernel is not None, (
            f"no kernel started: {proc.poll()} {proc.stderr.read() if proc.poll() is not None else ''}"
        )
        assert any(tmpdir.iterdir()), "the run holds its scratch directory in TMPDIR"
        time.sleep(1.0)  # the kernel is up and working
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == status, err
    assert err.strip().splitlines()[-1] == f"stzlab report: {'interrupted' if status == 130 else 'terminated'}"
    assert not kernel.is_running() or kernel.status() == psutil.STATUS_ZOMBIE
    assert sorted(p.name for p in tmpdir.iterdir()) == []
    assert not out.exists()
