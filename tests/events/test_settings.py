"""The detector's settings have one definition (stzlab.events.settings.DetectorSettings):
the ``stzlab events`` options, ``detect``'s keywords and the JSON "settings" all follow it."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from stzlab import events
from stzlab.cli import build_parser
from stzlab.errors import ParameterError
from stzlab.events.settings import JSON_KEYS, DetectorSettings, Settings, from_args


def _sawtooth():
    """A clean stick-slip record: 1 MPa/s loading, a 0.5 MPa drop every 2 s."""
    t = np.arange(0, 20, 1e-3)
    tau = 5 + (t % 2.0) * 0.25
    return pd.DataFrame({"time": t, "shear_stress": tau})


def test_every_setting_is_an_option_of_the_events_command():
    parser = build_parser(only="events")
    sub = next(a for a in parser._actions if a.dest == "command").choices["events"]
    flags = {o for a in sub._actions for o in a.option_strings}
    for f in dataclasses.fields(DetectorSettings):
        assert (("--" + f.name.replace("_", "-")) in flags) == f.metadata["cli"], f.name


def test_the_options_given_become_the_settings_and_the_rest_keep_their_defaults():
    args = build_parser(only="events").parse_args(["events", "x.csv", "--min-drop", "0.3", "--glitch-fraction", "0.7"])
    got = from_args(args)
    assert got == DetectorSettings(min_drop=0.3, glitch_fraction=0.7)
    assert got.max_duration == 8.0 and got.glitch_window == 2.0 and got.min_duration == 0.0


def test_bad_settings_are_refused_with_their_name_and_range():
    with pytest.raises(ParameterError, match=r"min_drop = -1: must be a finite number > 0"):
        DetectorSettings(min_drop=-1)
    with pytest.raises(ParameterError, match=r"slope_window = \(0.8, 0.2\): need 0 <= start < end <= 1"):
        events.detect(_sawtooth(), slope_window=(0.8, 0.2))
    with pytest.raises(TypeError):
        events.detect(_sawtooth(), min_dorp=0.1)


def test_a_settings_record_and_keywords_detect_alike_and_the_json_shows_them():
    table = _sawtooth()
    by_keywords = events.detect(table, min_drop=0.2, smooth=0.01)
    by_record = events.detect(table, DetectorSettings(min_drop=0.2, smooth=0.01))
    assert len(by_record) == 9  # drops at t = 2, 4, ..., 18 s
    np.testing.assert_allclose(by_record["stress_drop"], 0.5, rtol=0.02)
    pd.testing.assert_frame_equal(by_keywords, by_record)
    shown = events.to_json_dict(by_record)["settings"]
    assert tuple(shown) == JSON_KEYS and "reach" not in shown
    assert shown["min_drop"] == 0.2 and shown["smooth"] == 0.01 and shown["glitch_fraction"] == 0.5
    assert set(JSON_KEYS) | {"reach"} == {f.name for f in dataclasses.fields(Settings)}
