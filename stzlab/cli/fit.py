"""``stzlab fit MODEL``: fit a friction model to a reduced lab table.

``stzlab fit rsf FILE``: rate-and-state spring-slider fits of every velocity step of FILE
(columns time [s], lp_disp [µm], mu; ``fitting.rsf_steps``), or of the step(s) in one
window (``--rows/--time``); ``--steps`` lists the steps found. Further models (``stzlab fit stz``)
are siblings (``fit_rsf``, ``fit_stz``): add a parser to ``_MODELS``.
"""

from ..errors import FitError
from .fit_rsf import add_rsf
from .fit_stz import add_stz


def register(sub):
    cmd = sub.add_parser("fit")
    models = cmd.add_subparsers(dest="model", metavar="MODEL")
    for add in _MODELS:
        add(models)
    cmd.set_defaults(func=_no_model)


def _no_model(args):
    raise FitError(
        "choose the model to fit: stzlab fit rsf FILE (every velocity step) or stzlab fit stz FILE "
        "(see stzlab fit rsf --help)"
    )


_MODELS = (add_rsf, add_stz)
