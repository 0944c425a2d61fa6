"""stzlab.data.unit_names: US customary units (psi, ksi, in, mil) are converted to lab units
on reading, so a record exported in psi and inches gives the catalogue of the same record in
MPa and µm. Guards the finding that such columns were kept as stored and a fit then failed
with a misleading message. Truth: NIST SP 811 (1 psi = 6894.757293168 Pa, 1 in = 25.4 mm)."""

import numpy as np
import pandas as pd
import pytest

from stzlab import data, events
from stzlab.data.unit_names import normalise_unit
from stzlab.recordmeta import meta_of
from stzlab.testing import synthetic

PSI_PA = 6894.757293168  # NIST SP 811, Appendix B.8
INCH_M = 0.0254  # exact


@pytest.mark.parametrize(
    "unit, lab, factor",
    [
        ("psi", "MPa", PSI_PA * 1e-6),
        ("PSI", "MPa", PSI_PA * 1e-6),
        ("ksi", "MPa", PSI_PA * 1e-3),
        ("in", "µm", INCH_M * 1e6),
        ("inch", "µm", INCH_M * 1e6),
        ("inches", "µm", INCH_M * 1e6),
        ("mil", "µm", INCH_M * 1e3),
        ("in/s", "µm/s", INCH_M * 1e6),
    ],
)
def test_us_customary_units_convert_to_lab_units(unit, lab, factor):
    got_unit, got_factor = normalise_unit(unit)
    assert got_unit == lab
    assert got_factor == pytest.approx(factor, rel=1e-12)


def _write(table, path, stress_unit, length_unit, stress_per_mpa, length_per_um, digits=9):
    out = pd.DataFrame(
        {
            "time": table["time"],
            f"shear_stress({stress_unit})": table["shear_stress"] * stress_per_mpa,
            f"normal_stress({stress_unit})": table["normal_stress"] * stress_per_mpa,
            f"lp_disp({length_unit})": table["lp_disp"] * length_per_um,
        }
    )
    out.to_csv(path, index=False, float_format=f"%.{digits}g")
    return path


def test_a_record_in_psi_and_inches_gives_the_catalogue_of_the_same_record_in_mpa_and_um(tmp_path):
    table = synthetic.generate(synthetic.SHAPES["glass_beads"], seed=3).table
    lab = data.read(_write(table, tmp_path / "lab.csv", "MPa", "um", 1.0, 1.0))
    us = data.read(_write(table, tmp_path / "us.csv", "psi", "in", 1e6 / PSI_PA, 1e-6 / INCH_M))
    assert meta_of(us).units["shear_stress"] == "MPa" and meta_of(us).units["lp_disp"] == "µm"
    assert any("converted from 'psi' to 'MPa'" in w for w in meta_of(us).warnings)
    np.testing.assert_allclose(us["shear_stress"], lab["shear_stress"], rtol=1e-8)
    np.testing.assert_allclose(us["lp_disp"], lab["lp_disp"], rtol=1e-8)
    a, b = events.detect(lab), events.detect(us)
    assert len(a) > 5 and len(a) == len(b)
    for column in ("t_onset", "t_end", "stress_drop", "slip", "loading_slope"):
        np.testing.assert_allclose(b[column], a[column], rtol=1e-6, atol=1e-9)


def test_a_units_row_in_ksi_converts_too(tmp_path):
    path = tmp_path / "ksi.csv"
    path.write_text("time,shear_stress\ns,ksi\n" + "".join(f"{i},{0.5 + 0.001 * i}\n" for i in range(50)))
    got = data.read(path)
    assert meta_of(got).units["shear_stress"] == "MPa"
    assert got["shear_stress"].iloc[0] == pytest.approx(0.5 * PSI_PA * 1e-3, rel=1e-12)
