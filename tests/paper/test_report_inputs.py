"""``stzlab report``'s inputs are resolved and checked before the kernel starts: a relative
--params file reaches the notebook (which runs in a scratch directory) as an absolute path
to the same file, and a record whose normal-stress column is not the applied stress in MPa
is refused in one line when the STZ fit needs it (``data.plausible.normal_stress_doubt``,
the reader's own doubt), and allowed with --normal-stress or --no-fit."""

import json
import os

import numpy as np
import pytest

from stzlab.cli import main
from stzlab.data import plausible
from stzlab.paper import record
from stzlab.testing import synthetic


@pytest.fixture()
def captured(monkeypatch):
    """The values ``record.build`` receives (the notebook's parameters); the run stops there."""
    seen = {}

    def fake_build(path, out, values, nb_dir=None):
        seen.update(values, record=path)
        raise SystemExit(0)

    monkeypatch.setattr(record, "build", fake_build)
    return seen


def _csv(path, normal_stress):
    table = synthetic.generate(synthetic.Shape(duration=30.0, rate_hz=10.0)).table
    if normal_stress is not None:
        table["normal_stress"] = normal_stress(table)
    table.to_csv(path, index=False)
    return path


@pytest.mark.parametrize("shape", ["bare", "dot_slash", "parent"])
def test_relative_params_reach_the_notebook_as_the_same_file(tmp_path, monkeypatch, captured, shape):
    sub = tmp_path / "presets"
    sub.mkdir()
    start = sub / "my start.json"
    start.write_text(json.dumps({"r0": 2e-3}))
    rec = _csv(tmp_path / "rec.csv", None)
    cwd = {"bare": sub, "dot_slash": sub, "parent": tmp_path / "elsewhere"}[shape]
    cwd.mkdir(exist_ok=True)
    given = {"bare": "my start.json", "dot_slash": "./my start.json", "parent": "../presets/my start.json"}[shape]
    monkeypatch.chdir(cwd)
    with pytest.raises(SystemExit):
        main(["report", str(rec), "--params", given, "--out", str(tmp_path / "out")])
    got = captured["params"]
    assert os.path.isabs(got) and os.path.samefile(got, start)
    monkeypatch.chdir(tmp_path / "out" if (tmp_path / "out").exists() else "/")  # the scratch directory elsewhere
    assert os.path.samefile(got, start)


def test_a_preset_name_stays_a_preset_name(tmp_path, monkeypatch, captured):
    rec = _csv(tmp_path / "rec.csv", None)
    (tmp_path / "table1").write_text("not a preset")  # a file named like the preset: the preset wins
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit):
        main(["report", str(rec), "--params", "table1", "--out", str(tmp_path / "out")])
    assert captured["params"] == "table1"


#: normal-stress columns that are not the applied stress in MPa (the true one is ~8 MPa)
JUNK = {
    "volts": lambda t: 5e-5 * (1 + 0.01 * np.sin(t["time"])),  # a raw channel: shear/normal ~ 1e5
    "kilopascal": lambda t: 8000.0 + 0 * t["time"],  # kPa read as MPa: friction ~ 6e-4
    "zeros": lambda t: 0.0 * t["time"],  # <= 0 everywhere
}


@pytest.mark.parametrize("junk", sorted(JUNK))
def test_junk_normal_stress_is_refused_before_the_kernel(tmp_path, capsys, monkeypatch, junk):
    rec = _csv(tmp_path / "rec.csv", JUNK[junk])
    monkeypatch.setattr(record, "build", lambda *a, **k: pytest.fail("the notebook started"))
    out = tmp_path / "out"
    assert main(["report", str(rec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stzlab report: error:"), err
    assert "normal_stress" in err and "--normal-stress" in err and "--no-fit" in err
    assert not out.exists()


@pytest.mark.parametrize("extra", [["--normal-stress", "8"], ["--no-fit"]])
def test_junk_normal_stress_passes_with_a_constant_or_without_the_fit(tmp_path, captured, extra):
    rec = _csv(tmp_path / "rec.csv", JUNK["volts"])
    with pytest.raises(SystemExit):
        main(["report", str(rec), *extra, "--out", str(tmp_path / "out")])
    assert captured["record"] == str(rec)


def test_the_refusal_is_the_readers_doubt():
    """The report refuses exactly what the reader doubts: a good column passes, and a column
    one decade off the friction range is doubted (the rule's bound, friction 0-5, holds)."""
    t = np.arange(100.0)
    base = {"time": t, "shear_stress": 4.0 + 0 * t}
    import pandas as pd

    assert plausible.normal_stress_doubt(pd.DataFrame(dict(base, normal_stress=8.0 + 0 * t))) is None
    assert plausible.normal_stress_doubt(pd.DataFrame(dict(base, normal_stress=1.0 + 0 * t))) is None  # mu 4
    assert plausible.normal_stress_doubt(pd.DataFrame(dict(base, normal_stress=0.5 + 0 * t)))  # mu 8
