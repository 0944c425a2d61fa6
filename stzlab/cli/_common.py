"""Options shared by several sub-commands."""

from ..model.params import load_params, parse_assignments


def add_param_options(parser):
    """--params PRESET|FILE and repeatable --param NAME=VALUE."""
    parser.add_argument("--params", metavar="PRESET|FILE", default=None,
                        help="parameter preset name (see `stzlab params --list`) or JSON file {symbol: value} (SI)")
    parser.add_argument("--param", metavar="NAME=VALUE", action="append", default=[],
                        help="override one parameter (paper symbol, Table 1 SI units); repeatable")


def params_from_args(args):
    """STZParams from --params and --param."""
    return load_params(args.params, parse_assignments(args.param))
