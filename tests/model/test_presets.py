"""What ``stzlab params --list`` says of a preset holds (``stzlab.model.presets``): table1-r0x10
stick-slips periodically at 5 µm/s from 2 to 8 MPa with 23-30 s recurrences and slides
steadily at 8 MPa from about 5.2 µm/s; each claim checked by a model run and the detector."""

import json

import pytest

from stzlab import events
from stzlab.integrate import simulate
from stzlab.loading import constant_rate
from stzlab.model import presets
from stzlab.model.presets import load_params


def _late_recurrences(p, v, duration=300.0):
    table = simulate(load_params("table1-r0x10"), constant_rate(velocity=v, normal_stress=p, duration=duration), dt=0.1)
    cat = events.detect(table.table())
    return cat.recurrence.dropna().to_numpy()[-4:]


def test_the_description_names_the_regimes_checked_here():
    text = json.loads((presets.PRESET_DIR / "table1-r0x10.json").read_text())["_description"]
    assert "at 5 µm/s periodic stick-slip at 2-8 MPa" in text and "from about 5.2 µm/s" in text
    assert "23 s (8 MPa) to 30 s (2 MPa)" in text


@pytest.mark.parametrize(("p", "recurrence"), [(2.0, 30.0), (8.0, 23.0)])
def test_table1_r0x10_stick_slips_periodically_at_5_um_s(p, recurrence):
    late = _late_recurrences(p, 5.0)
    assert late.size == 4 and late.max() - late.min() < 0.05 * late.mean()  # periodic
    assert late.mean() == pytest.approx(recurrence, abs=1.0)


@pytest.mark.parametrize("v", [5.3, 6.0])
def test_table1_r0x10_slides_steadily_at_8_mpa_above_5_2_um_s(v):
    assert _late_recurrences(8.0, v).size == 0
