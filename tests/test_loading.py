"""``stzlab.loading``: the lab-unit constructors refuse values in SI units (issue 21: a loading in m/s ran silently)."""

import pytest

from stzlab import loading as L
from stzlab.errors import StzlabError


# ---------------------------------------------------------------------- loading, simulate
@pytest.mark.parametrize(
    "kwargs, says",
    [
        (dict(velocity=5e-6, normal_stress=8e6, duration=10.0), "8e+06 MPa is outside the plausible"),
        (dict(velocity=5e-6, normal_stress=8.0, duration=10.0), "5e-06 µm/s is outside the plausible"),
        (dict(velocity=1e9, normal_stress=8.0, duration=10.0), "1e+09 µm/s is outside the plausible"),
    ],
)
def test_constant_rate_in_si_units_is_refused(kwargs, says):
    """5e-6 m/s and 8e6 Pa are a lab's 5 µm/s and 8 MPa given in SI: the constructor takes
    µm/s and MPa and must say so rather than run a 8-TPa experiment."""
    with pytest.raises(StzlabError, match="µm/s and MPa") as err:
        L.constant_rate(**kwargs)
    assert says in str(err.value)


def test_lab_loadings_and_holds_still_pass():
    """Issue 21: lab loadings and holds still pass."""
    load = L.slide_hold_slide(velocity=10.0, slide=5.0, holds=[3.0], normal_stress=25.0)
    assert [s.velocity for s in load.segments] == pytest.approx([10.0, 0.0, 10.0])  # µm/s
