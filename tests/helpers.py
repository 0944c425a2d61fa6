"""Helpers several test folders share: a small Penn-State-style lab CSV, the CLI run as a
subprocess (the way a user runs it), and a saw-tooth stick-slip table with known onsets."""

import os
import subprocess
import sys

import numpy as np
import pandas as pd

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def lab_record(tmp_path, first_stress="4.3"):
    """rec.csv: 30 s at 10 Hz with the lab's own column names (pandas index column included);
    ``first_stress``: the first data row's shear-stress cell as written (a typo to test)."""
    t = np.arange(0.0, 30.0, 0.1)
    df = pd.DataFrame({"Time": t, "LPDisp": 5.0 * t, "ShearStress": 4.0 + 0.01 * t, "NormStress": 8.0})
    path = tmp_path / "rec.csv"
    df.to_csv(path)
    if first_stress != "4.3":
        lines = path.read_text().splitlines()
        cells = lines[1].split(",")
        cells[3] = first_stress
        lines[1] = ",".join(cells)
        path.write_text("\n".join(lines) + "\n")
    return path


def run_cli(*args, cwd=None):
    """``python -m stzlab ARGS`` in a subprocess with this checkout first on the path."""
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run(
        [sys.executable, "-m", "stzlab", *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd
    )


def sawtooth(n_events=5, period=10.0, drop=0.5, dt=1e-3):
    """Stick-slip saw-tooth with known onsets: load at drop/period MPa/s from 4.5 MPa, drop
    ``drop`` MPa in 3 ms at t = period, 2 period, ... (normal stress 8 MPa)."""
    t = np.arange(0.0, period * (n_events + 0.5), dt)
    phase = np.mod(t, period)
    tau = 4.5 + drop * phase / period
    falling = phase < 3e-3
    tau[falling & (t > 1)] = 4.5 + drop * (1 - phase[falling & (t > 1)] / 3e-3)
    rng = np.random.default_rng(0)
    return pd.DataFrame(
        {
            "time": t,
            "shear_stress": tau + rng.normal(0, 1e-3, t.size),
            "normal_stress": 8.0 + rng.normal(0, 1e-3, t.size),
        }
    )
