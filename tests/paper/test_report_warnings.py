"""What the report says about its record: each warning one line, said once, no Python
warning with a source path in the HTML; a failure in the kernel is one line naming the
report section (events, velocity steps, STZ fit) it came from."""

import re
import subprocess
import sys

import pytest

from stzlab.cli import main
from stzlab.paper import record, reproduce
from stzlab.testing import synthetic


@pytest.fixture(scope="module")
def beads(tmp_path_factory):
    """The glass-bead-like record as a lab writes it (junk NormStress column: a doubt, and
    the detector omits friction)."""
    return synthetic.generate("glass_beads").to_csv(tmp_path_factory.mktemp("warn") / "beads.csv")


@pytest.mark.slow
def test_the_report_says_each_problem_once_without_source_paths(beads, tmp_path):
    out = tmp_path / "rep"
    proc = subprocess.run(
        [sys.executable, "-m", "stzlab", "report", str(beads), "--no-fit", "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    html = (out / "beads.html").read_text()
    text = re.sub(r"<[^>]+>", " ", html)
    assert text.count("does not look like the applied stress") == 1
    assert "mu omitted" in text
    assert "UserWarning" not in text and not re.search(r"stzlab/[\w/]+\.py:\d+", text)
    said = [line for line in proc.stderr.splitlines() if "normal" in line]
    assert len(said) == 1 and said[0].startswith("stzlab report: warning:"), proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    "anchor, section",
    [
        ("steps = report.velocity_steps(table, max_steps=max_steps)", "Velocity steps"),
        ("cat, summary, late = report.event_catalogue(table)", "Slip events"),
    ],
)
def test_a_kernel_error_is_one_line_naming_its_section(beads, tmp_path, monkeypatch, capsys, anchor, section):
    broken = tmp_path / "nb"
    broken.mkdir()
    source = (reproduce.notebooks_dir() / record.NOTEBOOK).read_text()
    assert anchor in source
    (broken / record.NOTEBOOK).write_text(
        source.replace(anchor, "import numpy as np; np.histogram([1.0, 1.0 + 2e-16], bins=20)")
    )
    out = tmp_path / "rep"
    assert (
        main(["report", str(beads), "--normal-stress", "8", "--no-fit", "--notebooks", str(broken), "--out", str(out)])
        == 2
    )
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"({section}" in err and "Too many bins" in err, err
    assert not out.exists()
