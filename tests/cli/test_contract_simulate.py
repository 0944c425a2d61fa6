"""The CLI contract of ``stzlab simulate``: bad paths, numeric options and input-table cells give one
line on stderr and exit 2, never a traceback, and touch no input and no file that existed
before (cases generated from the parser by tests/cli/contract.py)."""

import pytest

from . import contract

COMMANDS = [("simulate",)]
(PATHS, PATH_IDS), (NUMBERS, NUMBER_IDS), (CELLS, CELL_IDS) = contract.cases_of(*COMMANDS)


@pytest.mark.parametrize("words, case, pos, opts", PATHS, ids=PATH_IDS)
def test_bad_path_is_one_line_exit_2_and_touches_nothing(words, case, pos, opts, files, workdir, capsys):
    contract.check_bad_path(words, case, pos, opts, files, workdir, capsys)


@pytest.mark.parametrize("words, flag, value", NUMBERS, ids=NUMBER_IDS)
def test_numeric_option_is_accepted_or_one_line_exit_2(words, flag, value, files, workdir, capsys):
    contract.check_numeric_option(words, flag, value, files, workdir, capsys)


@pytest.mark.parametrize("words, dest, table, column, value", CELLS, ids=CELL_IDS)
def test_table_cell_is_accepted_or_one_line_exit_2(words, dest, table, column, value, files, workdir, capsys):
    contract.check_table_cell(words, dest, table, column, value, files, workdir, capsys)
