"""The typed table metadata (stzlab.recordmeta, events.catalogue.CatalogueMeta).

Guards issue 31 item 1: metadata travelled as 16 string keys in pandas' experimental
``attrs``, which ``pd.concat`` drops and ``DataFrame.to_parquet`` JSON-encodes. The truths
here are pandas' documented behaviour and the files stzlab wrote before the record existed.
"""

import copy
import dataclasses
import json

import pandas as pd
import pytest

from stzlab import data
from stzlab.events.catalogue import CatalogueMeta, catalogue_meta, with_catalogue_meta
from stzlab.recordmeta import Chunk, RecordMeta, record_meta, with_record_meta


def _table(**meta):
    t = pd.DataFrame({"time": [0.5, 1.0], "shear_stress": [1.0, 2.0]})
    return with_record_meta(t, RecordMeta(units={"time": "s", "shear_stress": "MPa"}, **meta))


def test_a_record_is_frozen_and_changed_by_replace():
    meta = record_meta(_table(warnings=("a",)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        meta.warnings = ()
    assert meta.with_warnings("b").warnings == ("a", "b") and meta.warnings == ("a",)


def test_the_record_survives_copies_slices_and_pandas_parquet(tmp_path):
    t = _table(source="x.csv", warnings=("w",), chunk=Chunk(3, 2))
    want = record_meta(t)
    assert record_meta(copy.deepcopy(t)) == want
    assert record_meta(t.iloc[:1]) == want and record_meta(t[["time"]]) == want
    t.to_parquet(tmp_path / "p.parquet")  # pandas JSON-encodes attrs: an object would raise here
    assert record_meta(pd.read_parquet(tmp_path / "p.parquet")) == want


def test_a_concat_of_differing_tables_reads_as_the_empty_record():
    """pandas: concat of tables whose attrs differ has attrs {} -- no KeyError downstream."""
    mixed = pd.concat([_table(source="a"), _table(source="b")])
    assert record_meta(mixed) == RecordMeta()
    assert record_meta(pd.concat([_table(source="a"), _table(source="a")])).source == "a"


def test_changing_a_read_record_leaves_the_table_unchanged():
    t = _table()
    record_meta(t).units["time"] = "ms"  # a caller that forgets the record is read-only
    assert record_meta(t).units["time"] == "s"


def test_flat_attrs_of_the_old_convention_read_as_their_record():
    t = pd.DataFrame({"time": [1.0]})
    t.attrs = {"units": {"time": "s"}, "source": "old", "warnings": ["w"], "chunk": {"first_row": 4, "rows": 1}}
    meta = record_meta(t)
    assert (meta.units, meta.source, meta.warnings, meta.chunk) == ({"time": "s"}, "old", ("w",), Chunk(4, 1))


def test_parquet_layout_is_the_flat_json_of_before(tmp_path):
    """stzlab's Parquet metadata keeps one key per field, so older readers and files agree."""
    import pyarrow.parquet as pq

    t = _table(source="x", reduction=({"step": "zero", "column": "shear_stress", "row": 0},))
    data.write(t, tmp_path / "t.parquet")
    stored = json.loads(pq.read_table(tmp_path / "t.parquet").schema.metadata[b"stzlab"])
    assert stored["units"] == {"time": "s", "shear_stress": "MPa"}
    assert stored["reduction"] == [{"step": "zero", "column": "shear_stress", "row": 0}]
    assert "kind" not in stored and "chunk" not in stored


def test_a_parquet_file_of_the_old_layout_still_reads(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    old = {"units": {"time": "s", "shear_stress": "MPa"}, "source": "lab.csv", "sha256": "ab", "format": "text"}
    old["reduction"] = [{"step": "zero", "column": "shear_stress", "row": 0}]
    arrow = pa.table({"time": [0.0, 1.0], "shear_stress": [1.0, 2.0]})
    pq.write_table(arrow.replace_schema_metadata({"stzlab": json.dumps(old)}), tmp_path / "old.parquet")
    meta = record_meta(data.read(tmp_path / "old.parquet"))
    assert meta.units == old["units"] and list(meta.reduction) == old["reduction"]
    assert meta.origin == {"source": "lab.csv", "sha256": "ab", "format": "text", "variant": None}
    assert meta.format == "parquet"


def test_catalogue_and_record_are_told_apart():
    cat = with_catalogue_meta(pd.DataFrame({"t_onset": [1.0]}), CatalogueMeta(source="r", aseismic_fraction=0.25))
    assert catalogue_meta(cat).aseismic_fraction == 0.25
    assert record_meta(cat).source == "r"  # a catalogue read as a record keeps what both have
    rec = _table(source="r")
    assert catalogue_meta(rec).source == "r" and catalogue_meta(rec).settings == {}
    assert catalogue_meta(cat.copy()) == catalogue_meta(cat)


def test_group_value_falls_back_to_the_median_normal_stress():
    meta = CatalogueMeta(normal_stress=5.0, group={"velocity": 10.0})
    assert meta.value_of("normal_stress") == 5.0 and meta.value_of("velocity") == 10.0
    assert meta.value_of("layer_thickness") is None
