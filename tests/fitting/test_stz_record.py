"""stzlab.fitting.stz_record: an STZ fit takes one loading (docs/rsf.md: a record whose
load-point velocity, first third against last, or whose normal stress, 5-95 % range, spreads
by more than 10 % of its value holds several: refused). Truth: records of known velocities
and normal stresses."""

import numpy as np
import pandas as pd
import pytest

from stzlab.errors import FitError
from stzlab.fitting import stz_record


def _record(v_change=0.0, sn_change=0.0):
    """time [s], lp_disp [µm], shear and normal stress [MPa] over 60 s at 100 Hz: 5 µm/s, then
    5 (1 + ``v_change``) from 30 s; 8 MPa, then 8 + ``sn_change`` from 30 s."""
    t = np.arange(6000) / 100.0
    v = np.where(t < 30.0, 5.0, 5.0 * (1.0 + v_change))
    lp = np.concatenate(([0.0], np.cumsum(v[:-1] / 100.0)))
    sn = np.where(t < 30.0, 8.0, 8.0 + sn_change)
    return pd.DataFrame({"time": t, "lp_disp": lp, "shear_stress": 0.6 * sn, "normal_stress": sn})


@pytest.mark.parametrize(
    "v_change, sn_change, refused",
    [
        (0.05, 0.0, None),  # 5 µm/s against 5.25: one loading (a 2.5 % spread about the mean)
        (0.6, 0.0, "load-point velocity changes"),  # 5 against 8 µm/s: ~25 % about the mean
        (0.0, 0.4, None),  # 8 against 8.4 MPa: 5 % of the level
        (0.0, 2.0, "normal stress changes"),  # 8 against 10 MPa: 25 %
    ],
)
def test_a_record_of_several_loadings_is_refused(v_change, sn_change, refused):
    """LOADING_SPREAD (0.1): a spread of 10 or 0.1 times it turns one of each pair around."""
    table = _record(v_change, sn_change)
    if refused is None:
        stz_record.one_loading(table)
    else:
        with pytest.raises(FitError, match=refused):
            stz_record.one_loading(table)
