"""Fixtures of the CLI contract tests (tests/cli/contract.py, tests/cli/test_contract_*.py)."""

import pytest

from . import contract


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Valid inputs of every command, and a directory this process cannot write."""
    yield from contract.make_files(tmp_path_factory)  # removes the read-only directory after


@pytest.fixture
def workdir(tmp_path, files):
    """A fresh output directory with a pre-existing copy of every output the base writes."""
    (tmp_path / "nb").mkdir()
    return tmp_path
