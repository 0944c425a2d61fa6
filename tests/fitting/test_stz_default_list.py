"""fitting.stz_defaults: README's fit-stz row, docs/rsf.md §6, ``fit stz --help`` and
``report --help`` name the default varied set and start the code uses, read from the one
list (change DEFAULT_VARY or DEFAULT_START and these turn red until the texts follow)."""

import argparse
import pathlib
import re

from stzlab.fitting import stz_defaults as D
from stzlab.fitting import stz_search

ROOT = pathlib.Path(__file__).resolve().parents[2]


def flat(text):
    return re.sub(r"\s+", " ", text)


def help_of(*words):
    from stzlab.cli import build_parser

    sub = build_parser()
    for w in words:
        sub = next(a for a in sub._actions if isinstance(a, argparse._SubParsersAction)).choices[w]
    return flat(sub.format_help())


def test_readme_row_and_docs_section_6_name_the_default_varied_set():
    listed = ",".join(D.DEFAULT_VARY)
    row = next(line for line in (ROOT / "README.md").read_text().splitlines() if line.startswith("| STZ fits"))
    assert f"`{listed}` varied" in row
    for name in D.FIXED_BY_DEFAULT:
        assert re.search(rf"\b{name}\b[^|]*fixed", row)
    docs = (ROOT / "docs/rsf.md").read_text()
    section = docs[docs.index("## §6") : docs.index("## §7")]
    assert f"Without `--vary`: `{listed}`" in section
    for name in D.FIXED_BY_DEFAULT:
        assert f"{name} fixed at the start's value" in section
    assert stz_search.DEFAULT_VARY == D.DEFAULT_VARY and stz_search.default_vary() == list(D.DEFAULT_VARY)


def test_fit_stz_and_report_help_print_the_same_default_and_the_start_the_code_uses():
    from stzlab.paper import record

    text = flat(D.default_vary_text())
    assert text.startswith(",".join(D.DEFAULT_VARY))
    fit_help, report_help = help_of("fit", "stz"), help_of("report")
    assert text in fit_help and text in report_help
    assert f"start of the STZ fit (default {record.FIT_START})" in report_help
    assert f"(default {D.DEFAULT_START})" in fit_help and record.FIT_START == D.DEFAULT_START
    assert "glass-beads-8mpa" not in report_help  # the start it named before, which the code did not use
