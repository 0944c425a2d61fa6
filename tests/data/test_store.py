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


@pytest.fixture(scope="module")
def long_parquet(tmp_path_factory):
    """A Parquet file of 300,000 rows in 64 Ki-row groups (as stzlab writes), time in ms and
    an integer stress column: long reads go through the reused arrays (``stzlab.reuse``)."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    n = 300_000
    rng = np.random.default_rng(5)
    table = pa.table(
        {
            "Time(ms)": np.arange(n) * 0.1 + 3.0,
            "shear_stress": rng.normal(5.0, 1.0, n),
            "normal_stress": rng.integers(1, 9, n),
        }
    )
    path = tmp_path_factory.mktemp("long") / "long.parquet"
    pq.write_table(table, path, row_group_size=1 << 16)
    return path, table


def test_long_reads_hold_the_file_values_and_a_held_window_never_changes(long_parquet):
    import numpy as np

    from stzlab import reuse

    path, table = long_parquet
    names = ("time", "shear_stress", "normal_stress")
    with store.open_store(path, names, columns="time=Time(ms)") as s:
        assert isinstance(s, store.ParquetStore)
        first = s.read(names, 1000, 1000 + reuse.MIN_ROWS + 7)  # starts and stops inside row groups
        kept = {k: v.copy() for k, v in first.items()}
        second = s.read(names, 20_000, 20_000 + reuse.MIN_ROWS)  # a reused array is free only once first is let go
        for name, values in kept.items():
            np.testing.assert_array_equal(first[name], values)
        file_time = table.column("Time(ms)").to_numpy()
        np.testing.assert_array_equal(first["time"], file_time[1000 : 1000 + reuse.MIN_ROWS + 7] * 1e-3)
        np.testing.assert_array_equal(second["shear_stress"], table.column("shear_stress").to_numpy()[20_000:282_144])
        np.testing.assert_array_equal(first["normal_stress"], table.column("normal_stress").to_numpy()[1000:263_151])
        del first
        third = s.read(names, 5, 5 + reuse.MIN_ROWS)
        np.testing.assert_array_equal(third["time"], file_time[5 : 5 + reuse.MIN_ROWS] * 1e-3)
        np.testing.assert_array_equal(second["shear_stress"], table.column("shear_stress").to_numpy()[20_000:282_144])


def test_a_long_read_across_many_batches_of_row_groups_holds_the_file_values(tmp_path):
    """Row groups of 3,000 rows: a long read spans ~90 of them, decoded ``GROUPS_PER_READ``
    at a time, starting and stopping inside a group; every row equals the file's (ms to s)."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    from stzlab import reuse

    n = 300_000
    ms = np.arange(n) * 0.1 + 3.0
    stress = np.random.default_rng(6).normal(5.0, 1.0, n)
    path = tmp_path / "groups.parquet"
    pq.write_table(pa.table({"Time(ms)": ms, "shear_stress": stress}), path, row_group_size=3_000)
    names = ("time", "shear_stress")
    with store.open_store(path, names, columns="time=Time(ms)") as s:
        assert isinstance(s, store.ParquetStore)
        assert reuse.kept(reuse.MIN_ROWS) and (reuse.MIN_ROWS + 1_234) // 3_000 > 8 * store.GROUPS_PER_READ
        for a in (1_001, 2_999, 3_000, n - reuse.MIN_ROWS - 17):
            b = min(a + reuse.MIN_ROWS + 1_234, n)
            got = s.read(names, a, b)
            np.testing.assert_array_equal(got["time"], ms[a:b] * 1e-3)
            np.testing.assert_array_equal(got["shear_stress"], stress[a:b])
            del got
        calls = []
        handle = s._handle

        class Counting:  # the file handle, counting the row groups each decode asks for
            def read_row_groups(self, groups, **kw):
                calls.append(len(groups))
                return handle.read_row_groups(groups, **kw)

        s._handle = Counting()
        s.read(("shear_stress",), 0, n)
        assert max(calls) == 8 and sum(calls) == n // 3_000  # docs/events.md: 8 row groups at a time
