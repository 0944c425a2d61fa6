"""``events.columns.Columns``, the pandas-free catalogue of ``stzlab events``: its rows,
its statistics and its DataFrame are those of the same catalogue made as a DataFrame
(``make_catalogue``, the Python API), NaN and missing text included."""

import math

import numpy as np
import pandas as pd

from stzlab import events
from stzlab.events.catalogue import catalogue_columns, catalogue_meta, records, with_catalogue_meta
from stzlab.events.columns import Columns

ONSETS = [3.0, 1.0, 7.5, 12.0]
COLUMNS = {
    "t_end": [3.1, 1.2, 7.6, 12.05],
    "shear_stress_peak": [5.0, 5.2, math.nan, 5.1],
    "shear_stress_trough": [4.6, 4.7, 4.5, 4.65],
    "thickness_drop": [1.5, math.nan, 2.0, 1.0],
    "mu_peak": [0.62, 0.65, 0.6, 0.63],
    "mu_drop": [0.05, 0.06, math.nan, 0.04],
    "event_class": ["fast", None, "slow", "fast"],
}


def _both():
    light = with_catalogue_meta(catalogue_columns(ONSETS, **COLUMNS), source="x.parquet", aseismic_fraction=0.25)
    frame = with_catalogue_meta(events.make_catalogue(ONSETS, **COLUMNS), source="x.parquet", aseismic_fraction=0.25)
    return light, frame


def test_rows_are_the_dataframes_records():
    light, frame = _both()
    assert isinstance(light, Columns) and isinstance(frame, pd.DataFrame)
    assert light.columns == list(frame.columns) == list(events.CATALOG_COLUMNS)
    assert len(light) == len(frame) == 4
    assert records(light) == records(frame)
    first = records(light)[0]  # rows sorted by onset: t = 1 s, the class not given
    assert first["t_onset"] == 1.0 and first["event_class"] is None and first["recurrence"] is None


def test_json_and_summary_equal_the_dataframes():
    light, frame = _both()
    assert events.to_json_dict(light) == events.to_json_dict(frame)
    summary = events.summarize(light)
    assert summary["n_events"] == 4
    assert summary["recurrence_mean"] == np.mean(np.diff(sorted(ONSETS)))  # independent: from the onsets
    assert summary["aseismic_fraction"] == 0.25


def test_to_frame_is_the_dataframe_with_its_metadata():
    light, frame = _both()
    pd.testing.assert_frame_equal(light.to_frame(), frame)
    assert catalogue_meta(light.to_frame()) == catalogue_meta(frame)
    sub = light[["t_onset", "recurrence"]]
    assert sub.columns == ["t_onset", "recurrence"] and catalogue_meta(sub).source == "x.parquet"
