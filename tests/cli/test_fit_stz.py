"""``stzlab fit stz`` on a record of several loadings: ``--segment-by`` takes the column
``events`` takes, a contradiction or an objective of one loading is one line on stderr and
exit 2, before any model run; --help says how --max-nfev is split between the fit's stages
(and renders: argparse formats help strings, so a '%' in them is an error)."""

import numpy as np
import pandas as pd
import pytest

from stzlab.cli import main
from stzlab.fitting import stz_defaults

from . import contract


@pytest.fixture
def two_velocities(tmp_path):
    """5 µm/s, then 6 µm/s from 150 s, at 8 MPa (a friction of 0.5: nothing is fitted)."""
    t = np.arange(0.0, 300.0, 0.1)
    lp = np.where(t < 150.0, 5.0 * t, 750.0 + 6.0 * (t - 150.0))
    path = tmp_path / "two.csv"
    pd.DataFrame({"time": t, "shear_stress": 4.0, "normal_stress": 8.0, "lp_disp": lp}).to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--segment-by", "layer_thickness"], "invalid choice"),
        (["--segment-by", "normal_stress", "--normal-stress", "8"], "leave --normal-stress out"),
        (["--objective", "pointwise"], "holds 2 loadings: the pointwise objective fits one"),
    ],
)
def test_a_joint_fit_it_cannot_run_is_one_line_and_exit_2(two_velocities, extra, words, capsys):
    code, err = contract.run(["fit", "stz", str(two_velocities), *extra], capsys)
    assert code == 2 and err.count("\n") == 1 and words in err, err


def test_the_help_says_how_the_budget_is_split(capsys):
    with pytest.raises(SystemExit) as info:
        main(["fit", "stz", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert info.value.code == 0
    assert f"model runs of the whole fit (default {stz_defaults.DEFAULT_MAX_NFEV})" in out
    assert f"at most N/{1 / stz_defaults.GLOBAL_SHARE:g} of them" in out and "share the rest" in out
