"""The public API (``stzlab.__all__``, ``ModelSpec``, ``Format``) is documented the numpydoc
way: a one-line summary, then the sections a user reads (issue 31: half the docstrings
opened without a summary line, the public API had four numpydoc sections)."""

import inspect

import pytest

import stzlab
from stzlab.data.formats.registry import Format
from stzlab.model.spec import ModelSpec

#: public names whose docstrings do not carry numpydoc sections yet: none
SECTIONS_PENDING = set()

PUBLIC = {name: getattr(stzlab, name) for name in stzlab.__all__} | {"ModelSpec": ModelSpec, "Format": Format}


def _sections(doc):
    """numpydoc section names of ``doc`` (a title line over a line of dashes as long)."""
    lines = [line.strip() for line in doc.splitlines()]
    return {a for a, b in zip(lines, lines[1:]) if a and b and set(b) == {"-"} and len(b) == len(a)}


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_names_open_with_a_one_line_summary(name):
    doc = inspect.getdoc(PUBLIC[name]) or ""
    lines = doc.splitlines()
    assert lines and lines[0].strip(), f"{name}: no docstring"
    assert len(lines) == 1 or not lines[1].strip(), f"{name}: the summary runs over one line: {lines[:2]}"
    assert lines[0].rstrip().endswith("."), f"{name}: the summary is not a sentence: {lines[0]!r}"


@pytest.mark.parametrize("name", sorted(set(PUBLIC) - SECTIONS_PENDING))
def test_public_callables_have_numpydoc_sections(name):
    obj = PUBLIC[name]
    if isinstance(obj, type) and issubclass(obj, Exception):
        return  # an exception is documented by its summary and its subclasses
    found = _sections(inspect.getdoc(obj) or "")
    if isinstance(obj, type):
        assert found & {"Parameters", "Attributes"}, f"{name}: no Parameters or Attributes section"
    else:
        assert "Parameters" in found and "Returns" in found, f"{name}: sections {sorted(found)}"


def test_the_section_check_can_fail():
    assert _sections("Summary.\n\nParameters\n----------\nx : int\n") == {"Parameters"}
    assert _sections("Summary.\n\nParameters\n-----\nx : int\n") == set()
