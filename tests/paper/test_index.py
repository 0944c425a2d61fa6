"""The reproduce index a reader sees: counts, reasons, the last line, hidden code, no paths."""

import pathlib
import subprocess

import nbformat

from stzlab.paper import index as IX
from stzlab.paper import reproduce, staging

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _row(verdict, role="prediction", counts=True, claim="c"):
    return {
        "source": "s",
        "claim": claim,
        "stated": "x",
        "measured": "y",
        "verdict": verdict,
        "counts": counts,
        "role": role,
        "target": "",
        "base_rate": None,
    }


def test_target_counters_count_target_rows():
    """Target rows do not count toward the verdict, but the counter counts them (was '0 of 0')."""
    rows = [_row("pass", "target", counts=False)] * 3 + [_row("fail")]
    assert IX.role_summary(rows) == "predictions: 0 of 1 pass; targets (not counted): 3 of 3 pass"
    assert IX.role_summary(rows[3:]) == "predictions: 0 of 1 pass"  # a table without targets: no '0 of 0'


def test_implied_predictions_are_counted_apart():
    rows = [_row("pass", counts=False) | {"base_rate": 0.95}, _row("pass") | {"base_rate": 0.3}]
    assert IX.role_summary(rows).startswith("predictions: 1 of 1 pass; implied by the targets (not counted): 1")


def test_a_failing_figure_names_its_failing_predictions_and_docs():
    oc = reproduce.Outcome(
        "fig6",
        "fig6_x",
        verdict="fail",
        claims=[_row("fail", claim="spread"), _row("pass"), _row("fail", "target", False, "t")],
    )
    text = IX.reason(oc)
    assert text.startswith("1 counted prediction(s) fail: spread") and "docs/reproduction.md#fig-6" in text
    assert IX.reason(reproduce.Outcome("fig2", "fig2_x", verdict="pass")) == ""


def test_last_line_counts_figures():
    outs = [reproduce.Outcome(f"fig{k}", "n", verdict=v) for k, v in zip(range(3), ("pass", "fail", "fail"))]
    assert IX.summary_line(outs, "reports") == "1 of 3 figures pass; 2 fail: see reports/index.html"


def test_every_report_has_a_docs_section():
    text = (ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8")
    for key in reproduce.NOTEBOOKS:
        anchor = IX.DOCS[key].split("#")[1]
        assert f'<a id="{anchor}"></a>' in text, key


def test_scrub_removes_absolute_paths(tmp_path):
    (tmp_path / "a.json").write_text(f'{{"p": "{tmp_path}/logs/x.ipynb", "q": "{ROOT}/notebooks/f.py"}}')
    staging.scrub(tmp_path, {tmp_path: ".", ROOT: "<repository>"})
    text = (tmp_path / "a.json").read_text()
    assert str(tmp_path) not in text and str(ROOT) not in text
    assert "./logs/x.ipynb" in text and "<repository>/notebooks/f.py" in text


def test_reports_hide_code_and_link_the_notebook(tmp_path):
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell("secret_source_line = 42")
    cell.outputs = [nbformat.v4.new_output("stream", text="visible output line\n")]
    nb.cells.append(cell)
    reproduce.export_html(nb, tmp_path / "r.html", source="logs/r.ipynb")
    html = (tmp_path / "r.html").read_text()
    assert "secret_source_line" not in html and "visible output line" in html
    assert 'href="logs/r.ipynb"' in html


def test_generated_reports_are_not_tracked_and_are_ignored():
    written = [
        "reports/index.html",
        "reports/index.json",
        "reports/figures/fig2_velocity_step.png",
        *(f"reports/{name}.html" for name in reproduce.NOTEBOOKS.values()),
    ]
    tracked = subprocess.run(
        ["git", "ls-files", *written], cwd=ROOT, capture_output=True, text=True, check=False
    ).stdout
    assert tracked == ""
    ignored = subprocess.run(
        ["git", "check-ignore", *written], cwd=ROOT, capture_output=True, text=True, check=False
    ).stdout
    assert sorted(ignored.split()) == sorted(written)


def test_a_failing_prediction_no_target_meeting_set_passes_is_said_to_be_the_models():
    """Base rate 0: the failure belongs to the model near its calibration (no set that meets
    the targets passes it), said in words; another base rate gives its count of the pool."""
    rows = [
        _row("fail", claim="drop") | {"base_rate": 0.0, "base_pool": 33},
        _row("fail", claim="rec") | {"base_rate": 15 / 33, "base_pool": 33},
    ]
    text = IX.reason(reproduce.Outcome("fig4", "fig4_x", verdict="fail", claims=rows))
    assert "no set of the 33 that meet the preset's targets passes it" in text.split("; measured y")[1]
    assert "15 of the 33 sets that meet the preset's targets pass it" in text
