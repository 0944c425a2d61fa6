"""``stzlab report``: the executed record report (HTML + JSON) on known-truth records, bad
input before any work, and a failed run that leaves the output directory as it was."""

import json
import re
import subprocess
import sys

import pytest

from stzlab.cli import main
from stzlab.data import read, reduce
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.paper import record, repository_path, reproduce
from stzlab.testing import synthetic


def run_cli(*args):
    proc = subprocess.run([sys.executable, "-m", "stzlab", "report", *map(str, args)], capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture(scope="module")
def beads(tmp_path_factory):
    """The glass-bead-like synthetic record as a lab writes it (pandas CSV, junk NormStress column)."""
    rec = synthetic.generate("glass_beads")
    return rec, rec.to_csv(tmp_path_factory.mktemp("report") / "beads.csv")


def _figures(html):
    return len(re.findall(r"<img [^>]*src=\"data:image/png", html))


def test_no_fit_report_on_a_known_truth_record(beads, tmp_path):
    rec, csv = beads
    code, out, err = run_cli(csv, "--normal-stress", "7.98", "--no-fit", "--out", tmp_path / "rep")
    assert code == 0, err
    doc = json.loads((tmp_path / "rep" / "beads.json").read_text())
    assert doc["summary"]["n_events"] == len(rec.truth)  # every known event found
    assert doc["late"]["recurrence"] == pytest.approx(rec.truth.t_onset.diff().iloc[1:].mean(), rel=0.02)
    assert doc["record"]["rows"] == len(rec.table) and len(doc["record"]["sha256"]) == 64
    assert doc["fit"] is None and doc["velocity_steps"] == []  # constant velocity: no step
    html = (tmp_path / "rep" / "beads.html").read_text()
    assert _figures(html) >= 2 and "No velocity step found" in html and "STZ fit skipped" in html
    assert "31 slip event(s)" in out


@pytest.mark.parametrize(
    "args, message",
    [
        (["--normal-stress", "-1"], r"--normal-stress -1 MPa: must be > 0 MPa"),
        (["--vary", "eps0"], r"--vary 'eps0': cannot fit eps0"),
        (["--params", "no-such-preset"], r"--params no-such-preset: no preset or file of that name"),
        ([], r"no normal_stress column for the STZ fit; give --normal-stress MPA, or use --no-fit"),
        (["--columns", "time=nope"], r"nope"),
    ],
)
def test_bad_input_is_one_line_before_any_work(tmp_path, args, message, capsys):
    csv = tmp_path / "rec.csv"
    synthetic.generate(synthetic.Shape(duration=30.0, rate_hz=10.0)).table.drop(columns="normal_stress").to_csv(
        csv, index=False
    )
    out = tmp_path / "rep"
    assert main(["report", str(csv), *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stzlab report: error:") and re.search(message, err), err
    assert not out.exists()


def test_failed_run_leaves_the_output_directory_as_it_was(beads, tmp_path, monkeypatch, capsys):
    _, csv = beads
    broken = tmp_path / "nb"
    broken.mkdir()
    source = (reproduce.notebooks_dir() / record.NOTEBOOK).read_text()
    (broken / record.NOTEBOOK).write_text(
        source.replace(
            "cat, summary, late = report.event_catalogue(table, detector)",
            "raise RuntimeError('the kernel fails here')",
        )
    )
    monkeypatch.setattr(reproduce, "notebooks_dir", lambda: broken)
    out = tmp_path / "rep"
    out.mkdir()
    (out / "beads.html").write_text("old report")
    assert main(["report", str(csv), "--normal-stress", "8", "--no-fit", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "the report failed in cell" in err and "the kernel fails here" in err and err.count("\n") == 1
    assert (out / "beads.html").read_text() == "old report" and sorted(p.name for p in out.iterdir()) == ["beads.html"]


@pytest.mark.slow
def test_report_with_stz_fit_recovers_the_generating_parameter(tmp_path):
    """A record made by the STZ model (paper-calibrated, mu2 known) fitted from mu2 + 3 %."""
    truth = load_params("paper-calibrated")
    tb = simulate(truth, constant_rate(velocity=5.0, normal_stress=8.0, duration=100.0), dt=0.02).table()
    csv = tmp_path / "stz.csv"
    tb.to_csv(csv, index=False)
    start = tmp_path / "start.json"
    start.write_text(json.dumps(dict(truth.to_dict(), mu2=truth.mu2 * 1.03)))
    code, _, err = run_cli(csv, "--params", start, "--vary", "mu2", "--out", tmp_path / "rep")
    assert code == 0, err
    doc = json.loads((tmp_path / "rep" / "stz.json").read_text())
    mu2 = doc["fit"]["params"]["mu2"]
    assert mu2["value"] == pytest.approx(truth.mu2, rel=2e-3)
    assert doc["fit"]["best"]["mu2"] == pytest.approx(mu2["value"])
    rec, mod = doc["fit"]["overlay"]["statistics"]["record"], doc["fit"]["overlay"]["statistics"]["model"]
    assert mod["recurrence"] == pytest.approx(rec["recurrence"], rel=0.01)
    assert _figures((tmp_path / "rep" / "stz.html").read_text()) >= 4  # events, per-event values, overlay, cycles


@pytest.mark.slow
def test_report_fits_the_velocity_steps_of_p655(tmp_path):
    """p655 (real data, velocity steps, no stick-slip), reduced with its recipe: the up-steps'
    a and b in the usual lab ranges (as the p655 report's claim), and a - b > 0 from 2.3 to 23 µm/s
    as its fits with k fixed find."""
    tb = reduce.apply(
        read(repository_path("data", "p655", "p655intact100l")),
        reduce.load_recipe(repository_path("data", "p655", "p655_recipe.toml")),
    )
    csv = tmp_path / "p655.csv"
    tb.to_csv(csv, index=False)
    code, _, err = run_cli(csv, "--no-fit", "--out", tmp_path / "rep")
    assert code == 0, err
    doc = json.loads((tmp_path / "rep" / "p655.json").read_text())
    up = [s for s in doc["velocity_steps"] if s["fit"] and 2 < s["velocities_um_s"][0] < 2.5]
    assert len(up) == 2  # p655 steps from 2.3 to 23 µm/s twice
    for s in up:
        p = s["fit"]["params"]
        assert 0.003 < p["a"]["value"] < 0.01 and 0.003 < p["b"]["value"] < 0.01 and p["a"]["value"] > p["b"]["value"]
    assert _figures((tmp_path / "rep" / "p655.html").read_text()) >= 2
