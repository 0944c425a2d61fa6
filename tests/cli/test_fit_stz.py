"""stzlab.cli.fit_stz: --help says how --max-nfev is split between the fit's stages (and
renders: argparse formats help strings, so a '%' in them is an error)."""

import pytest

from stzlab.cli import main
from stzlab.fitting import stz_defaults


def test_the_help_says_how_the_budget_is_split(capsys):
    with pytest.raises(SystemExit) as info:
        main(["fit", "stz", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert info.value.code == 0
    assert f"model runs of the whole fit (default {stz_defaults.DEFAULT_MAX_NFEV})" in out
    assert f"at most N/{1 / stz_defaults.GLOBAL_SHARE:g} of them" in out and "share the rest" in out
