"""``fitting.steps``: velocity steps given by the user are checked against the record (issue 21: invented velocity steps were fitted)."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from stzlab.errors import FitError
from stzlab.fitting import steps
from tests.helpers import run_cli as _cli


# ------------------------------------------------------------------------------- fit rsf
def constant_rate_record(v=5.0, n=4000, dt=0.01):
    """A constant-rate window: lp_disp = v t exactly (no step), friction noise only."""
    t = np.arange(n) * dt
    return pd.DataFrame({"time": t, "lp_disp": v * t, "mu": 0.6 + np.random.default_rng(2).normal(0, 2e-4, n)})


@pytest.mark.parametrize("given", [[1.0, 2.0, 3.0, 4.0, 5.0], [5.0, 50.0]])
def test_fit_rsf_refuses_velocities_the_record_does_not_show(tmp_path, given):
    """On a constant-rate window --velocities invented steps and fitted them, exit 0."""
    path = tmp_path / "flat.csv"
    constant_rate_record().to_csv(path, index=False)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "stzlab",
            "fit",
            "rsf",
            str(path),
            "--rows",
            "0:4000",
            "--stiffness",
            "0.01",
            "--velocities",
            ",".join(map(str, given)),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "do not match the record" in r.stderr and "moves at 5 µm/s" in r.stderr
    assert "no velocity step" in r.stderr


def test_given_velocities_of_a_real_step_are_accepted_and_wrong_ones_refused():
    """The record steps 2 -> 20 µm/s at t = 10 s: nominal 2.2, 22 pass (10 %), 2, 200 do not."""
    from stzlab.errors import FitError
    from stzlab.fitting import steps

    t = np.arange(0.0, 30.0, 0.02)
    lp = np.where(t < 10.0, 2.0 * t, 20.0 + 20.0 * (t - 10.0))
    rec = pd.DataFrame({"time": t, "lp_disp": lp, "mu": 0.6 + 0 * t})
    w = steps.window_from_table(rec, rows=(0, len(t)), velocities=[2.2, 22.0])
    assert w.change_times[0] == pytest.approx(10.0, abs=0.05)
    with pytest.raises(FitError, match="piece 2 .* moves at 20 µm/s, not 200"):
        steps.window_from_table(rec, rows=(0, len(t)), velocities=[2.0, 200.0])


def _step_table(bad=None):
    t = np.arange(0.0, 40.0, 0.01)
    lp = np.where(t < 20.0, 1.0 * t, 20.0 + 10.0 * (t - 20.0))
    mu = 0.6 + 0.005 * np.log(np.where(t < 20.0, 1.0, 10.0))
    table = pd.DataFrame({"time": t, "lp_disp": lp, "mu": mu})
    if bad is not None:
        table.loc[1500, "mu"] = bad
    return table


@pytest.mark.parametrize(
    "bad, message",
    [
        (1e30, r"row 1500, column 'mu': 1e\+30 is not a friction coefficient"),
        (np.inf, r"row 1500, column 'mu': inf is not a finite number"),
        (np.nan, r"row 1500, column 'mu': nan is not a finite number"),
    ],
)
def test_a_fit_window_with_one_absurd_or_missing_sample_is_refused_with_its_row(bad, message):
    """Found trying the product as a new user: a fit window with one absurd or missing sample is refused with its row."""
    assert steps.window_from_table(_step_table(), rows=(None, None)).velocities == pytest.approx((1.0, 10.0), rel=0.01)
    with pytest.raises(FitError, match=message):
        steps.window_from_table(_step_table(bad), rows=(None, None))


def test_a_velocity_step_with_displacement_in_metres_is_refused(tmp_path):
    """lp_disp written in metres in an unlabelled column: the measured 1 -> 3 µm/s step reads
    as 1e-6 -> 3e-6 µm/s, below any lab velocity; fitting it gave a - b four times the truth."""
    t = np.arange(0.0, 200.0, 0.1)
    v = np.where(t < 100.0, 1e-6, 3e-6)  # m/s
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.diff(t))])
    mu = 0.6 - 0.004 * np.log(v / 1e-6) * (1 - np.exp(-np.maximum(t - 100.0, 0.0) / 5.0))
    path = tmp_path / "vstep_m.csv"
    pd.DataFrame({"time": t, "lp_disp": x, "mu": mu}).to_csv(path, index=False)
    run = _cli("fit", "rsf", path, "--stiffness", "1e-3", "--time", "50:190")
    assert run.returncode == 2 and "is lp_disp in µm?" in run.stderr and "Traceback" not in run.stderr
