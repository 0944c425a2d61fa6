"""Adding a file format is one registration (stzlab.data.formats.registry): a toy format declared
here, and nothing else edited, is detected by its probe and read by ``read``,
``iter_chunks`` and the streaming detector's ``open_store``."""

import numpy as np
import pandas as pd
import pytest

from stzlab import data
from stzlab.cli._common import READERS
from stzlab.data.formats import registry
from stzlab.data.store import SpilledStore, open_store
from stzlab.errors import DataError

MAGIC = b"TOY1\n"


def _read(path, require=("time",)):
    """The toy format: a magic line, then 'time shear_stress' pairs, one per line."""
    values = np.loadtxt(path, skiprows=1, ndmin=2)
    table = pd.DataFrame({"time": values[:, 0], "shear_stress": values[:, 1]})
    table.attrs.update(format="toy", units={"time": "s", "shear_stress": "MPa"}, source=str(path))
    missing = [c for c in require if c not in table]
    if missing:
        raise DataError(f"{path}: no {missing}")
    return table


def _iter_chunks(path, rows, require=("time",), names=None):
    table = _read(path, require)
    if names is not None:
        table = table[[c for c in table.columns if c in names]]
    for first in range(0, len(table), rows):
        chunk = table.iloc[first : first + rows].copy()
        chunk.attrs = {**table.attrs, "chunk": {"first_row": first, "rows": len(chunk)}}
        yield chunk


@pytest.fixture
def toy(tmp_path):
    """A registered toy format (removed afterwards) and a file of it: 0.1 s sampling,
    shear stress 2 t + 1 MPa (the truth the reads are checked against)."""
    fmt = registry.Format(
        "toy", "a toy table", _read, _iter_chunks, probe=lambda head: head.data.startswith(MAGIC), order=5
    )
    registry.register(fmt)
    time = np.arange(7) * 0.1
    path = tmp_path / "record.anything"
    path.write_bytes(MAGIC + "".join(f"{t:.17g} {2 * t + 1:.17g}\n" for t in time).encode())
    yield path, time
    registry.unregister("toy")


def test_a_registered_format_is_sniffed_and_read(toy):
    path, time = toy
    assert data.format_of(path) == "toy"
    table = data.read(path)
    np.testing.assert_allclose(table["time"], time)
    np.testing.assert_allclose(table["shear_stress"], 2 * time + 1)
    chunks = list(data.iter_chunks(path, rows=3, names=["shear_stress", "time"]))
    assert [len(c) for c in chunks] == [3, 3, 1]
    np.testing.assert_allclose(pd.concat(chunks)["shear_stress"], 2 * time + 1)


def test_a_registered_format_takes_a_column_map_and_is_spilled(toy):
    path, time = toy
    mapped = data.read(path, columns="mu=shear_stress")  # column_map="apply": renamed after reading
    np.testing.assert_allclose(mapped["mu"], 2 * time + 1)
    with open_store(path, ("time", "shear_stress")) as store:
        assert isinstance(store, SpilledStore)
        got = store.read(["shear_stress"], 2, 5)["shear_stress"]
    np.testing.assert_allclose(got, 2 * time[2:5] + 1)


def test_an_unregistered_format_is_gone(toy):
    path, _ = toy
    registry.unregister("toy")
    assert data.format_of(path) == "text"  # the fallback probe is asked last
    with pytest.raises(DataError, match=r"unknown format 'toy'; use one of \['look', "):
        data.read(path, format="toy")


def test_probes_are_asked_in_order():
    assert [f.name for f in registry.probing()] == ["parquet", "look", "xlook_ascii", "text"]


def test_the_command_line_offers_every_built_in_format():
    """``--format``'s choices are a literal (``--help`` must not import the readers)."""
    assert READERS == data.FORMATS == ("look", "xlook_ascii", "text", "generic", "parquet")
