"""``data.store.open_store``: the format is resolved once and the ``Format`` passed on (issue
31: every CSV was sniffed twice by ``stzlab events``, once to pick the store and once more
by the spilled store's chunk reader)."""

import pytest

from stzlab import data
from stzlab.cli import main
from stzlab.data import reading, store
from stzlab.data.formats import registry
from stzlab.testing import synthetic


@pytest.fixture
def counted_sniffs(monkeypatch):
    """Paths ``reading.sniff_format`` (the content detection behind ``data.resolve``) was asked about."""
    calls, sniff = [], reading.sniff_format

    def counting(path):
        calls.append(path)
        return sniff(path)

    monkeypatch.setattr(reading, "sniff_format", counting)
    return calls


@pytest.fixture(scope="module")
def record_csv(tmp_path_factory):
    return synthetic.generate("fast_10hz").to_csv(tmp_path_factory.mktemp("rec") / "record.csv")


def test_a_spilled_store_sniffs_its_file_once(record_csv, counted_sniffs):
    with store.open_store(record_csv, ("time", "shear_stress")) as s:
        assert isinstance(s, store.SpilledStore) and s.n_rows > 0
    assert counted_sniffs == [str(record_csv)]


def test_stzlab_events_sniffs_a_csv_once(record_csv, counted_sniffs, capsys):
    assert main(["events", str(record_csv), "--json"]) == 0
    assert counted_sniffs == [str(record_csv)]


def test_a_resolved_format_is_passed_on_unchanged(record_csv, counted_sniffs):
    path, fmt = data.resolve(record_csv)
    assert isinstance(fmt, registry.Format) and fmt.name == "text"
    assert data.resolve(record_csv, fmt) == (path, fmt) and len(counted_sniffs) == 1
    assert data.read(record_csv, format=fmt).equals(data.read(record_csv))
