"""Slip events: detection on tables, the catalogue schema and its statistics.

``detect(table)`` catalogues the stress drops of a lab or simulated record, and
``detect_store(store)`` one of any length read chunk by chunk (``events.store``); the catalogue
schema lives in ``catalogue``, every statistic of a catalogue in ``stats`` (one
implementation each). Algorithm, defaults and columns: docs/events.md.
"""

from .catalogue import CATALOG_COLUMNS, make_catalogue, records
from .detect import detect, detect_store
from .native import native_catalogue
from .settings import DetectorSettings, Settings
from .signal import binned_scatter, noise_level
from .stats import (
    GROUP_COLUMNS,
    LATE_KEYS,
    SUMMARY_KEYS,
    group_statistics,
    late,
    late_statistics,
    loading_slopes,
    recurrence_slope,
    stick_mask,
    summarize,
    to_json_dict,
)

__all__ = [
    "CATALOG_COLUMNS",
    "DetectorSettings",
    "GROUP_COLUMNS",
    "LATE_KEYS",
    "SUMMARY_KEYS",
    "Settings",
    "binned_scatter",
    "detect",
    "detect_store",
    "group_statistics",
    "late",
    "late_statistics",
    "loading_slopes",
    "make_catalogue",
    "native_catalogue",
    "noise_level",
    "recurrence_slope",
    "records",
    "stick_mask",
    "summarize",
    "to_json_dict",
]
