"""The CLI contract covers every sub-command: each has a base invocation, declares its paths
to the output policy, and has its own contract file (tests/cli/test_contract_<command>.py)."""

import importlib
import pathlib

from stzlab.cli._common import path_specs

from .contract import BASES, LEAVES


def test_every_sub_command_has_a_base_invocation():
    assert set(LEAVES) == set(BASES)


#: options whose help mentions a file without naming one
NOT_PATHS = {("events", "group_by"), ("fit", "rows")}


def test_every_sub_command_declares_its_paths():
    """Every option that names a file or directory (metavar, name or help) is declared to the
    output policy."""
    pathlike = ("file", "path", "dir", ".csv", ".json", ".jsonl", ".toml", ".png")
    for words, parser in LEAVES.items():
        declared = {a.dest for a, _ in path_specs(parser)}
        for a in parser._actions:
            text = " ".join([str(a.metavar or ""), *a.option_strings, a.dest, a.help or ""]).lower()
            takes_value = a.nargs != 0  # flags (store_true, help, version) name no path
            if takes_value and any(p in text for p in pathlike) and (words[0], a.dest) not in NOT_PATHS:
                assert a.dest in declared, (words, a.dest)


def test_every_sub_command_has_its_contract_file():
    """The per-command files together run the cases of every sub-command, each once."""
    here = pathlib.Path(__file__).parent
    covered = []
    for path in sorted(here.glob("test_contract_*.py")):
        if path.stem != "test_contract_coverage":
            covered += importlib.import_module(f"{__package__}.{path.stem}").COMMANDS
    assert sorted(covered) == sorted(BASES)
