"""fitting.rsf_plausible: fitted a, b, Dc and k no lab gouge has are doubts. Guards the finding
that a p655 step (229 → 20 µm/s) returned implausible values without a word. Each bound has a
value inside it and one outside that a tenfold move of the bound (either way) would misjudge;
the loading slope is checked against a synthetic step of known stiffness."""

import numpy as np
import pytest

from stzlab.fitting import rsf, rsf_plausible, steps
from tests.fitting.test_rsf_fit import TRUE, synthetic


@pytest.mark.parametrize("name", ["a", "b", "b2"])
def test_a_b_beyond_a_tenth_are_doubts(name):
    assert rsf_plausible.value_doubts({name: 0.05}) == []  # a bound ten times tighter would flag it
    assert rsf_plausible.value_doubts({name: -0.05}) == [] or name == "b"  # a negative b: its own doubt
    (line,) = rsf_plausible.value_doubts({name: 0.5})  # a bound ten times looser would not
    assert f"{name} = 0.5 is implausible" in line
    assert len(rsf_plausible.value_doubts({name: -0.5})) == 1


def test_a_negative_b_is_a_doubt():
    """b < 0 (TR2's velstep3 record gives b = −0.0064 ± 9e-5 under the aging law): after the
    direct effect friction would keep moving the same way; b ≥ 0 and a negative b2 are not."""
    (line,) = rsf_plausible.value_doubts({"a": 0.01, "b": -0.0064})
    assert line.startswith("b = -0.0064 is negative")
    assert rsf_plausible.value_doubts({"a": 0.01, "b": 0.0}) == []
    assert rsf_plausible.value_doubts({"a": 0.01, "b": 0.004, "b2": -0.002}) == []


@pytest.mark.parametrize("name", ["Dc", "Dc2"])
def test_dc_outside_a_tenth_of_a_micron_to_ten_millimetres_is_a_doubt(name):
    for inside in (0.5, 5_000.0):  # flagged if the lower bound rose or the upper fell tenfold
        assert rsf_plausible.value_doubts({name: inside}) == []
    for outside in (0.05, 50_000.0):  # passed if the lower bound fell or the upper rose tenfold
        (line,) = rsf_plausible.value_doubts({name: outside})
        assert f"{name} = {outside:.4g} µm is implausible" in line


def test_lab_values_raise_no_doubt():
    """Published lab gouge values (Marone 1998): a, b ~ 0.01, Dc ~ 10 µm."""
    assert rsf_plausible.value_doubts({"a": 0.007, "b": 0.01, "Dc": 12.0, "b2": 0.002, "Dc2": 300.0}) == []


def test_the_direct_effect_ends_where_friction_falls_back_by_a_fifth():
    """TURN_BACK (0.2): the direct effect's extreme is the maximum before friction first falls
    back by a fifth of it. A rise to 1.0 with a dip of 15 %, on to 1.5, a fall back by two
    thirds (the evolution effect, b/a of it), then a drift above 1.5 (a later trend, not the
    direct effect): the extreme is the 1.5. A rule of 0.02 stops at the dip, one of 2 never
    stops and takes the drift's end."""
    rise = np.concatenate(
        [
            np.linspace(0.0, 1.0, 50),
            np.linspace(1.0, 0.85, 10)[1:],
            np.linspace(0.85, 1.5, 40)[1:],
            np.linspace(1.5, 0.5, 40)[1:],
            np.linspace(0.5, 3.0, 100)[1:],
        ]
    )
    assert rise[rsf_plausible._first_extreme(rise)] == pytest.approx(1.5)


@pytest.fixture(scope="module")
def window():
    """A synthetic 2 → 20 µm/s step with k = 2e-3 /µm (tests/fitting/test_rsf_fit.py), sampled
    every 5 ms: 20 samples over the first half of the direct effect (a/k = 3.5 µm)."""
    return steps.window_from_table(synthetic("aging", n=6001), time=(None, None))


def test_too_few_samples_after_the_step_give_no_slope():
    """Sampled every 0.25 s (5 µm of load point) the direct effect is 3 samples: no slope,
    hence no stiffness doubt (every 0.2 s it is read: 2.2e-3 for the true 2e-3)."""
    coarse = steps.window_from_table(synthetic("aging", n=121), time=(None, None))
    assert rsf_plausible.loading_stiffness(coarse) is None
    assert rsf_plausible.stiffness_doubt(1.0, coarse) is None
    # MIN_SLOPE_SAMPLES (4) pinned from both sides: 3 samples give none (above), the 4-5 at
    # 0.2 s give the slope (a rule of 40 samples would refuse them, one of 0 read 3)
    finer = steps.window_from_table(synthetic("aging", n=151), time=(None, None))
    seen = rsf_plausible.loading_stiffness(finer)
    assert seen is not None and TRUE["k"] / 1.2 <= seen <= TRUE["k"] * 1.2, seen


def test_the_loading_slope_of_a_step_is_its_stiffness(window):
    """Within 20 % on an up-step; within a factor 2.5 (low) on the same step down."""
    seen = rsf_plausible.loading_stiffness(window)
    assert TRUE["k"] / 1.2 <= seen <= TRUE["k"] * 1.2, seen
    down = steps.window_from_table(synthetic("aging", n=6001, velocities=(20.0, 2.0)), time=(None, None))
    assert TRUE["k"] / 2.5 <= rsf_plausible.loading_stiffness(down) <= TRUE["k"], rsf_plausible.loading_stiffness(down)


@pytest.mark.parametrize("factor, doubted", [(5.0, False), (1 / 5, False), (50.0, True), (1 / 50, True)])
def test_a_stiffness_ten_times_off_the_loading_slope_is_a_doubt(window, factor, doubted):
    seen = rsf_plausible.loading_stiffness(window)
    line = rsf_plausible.stiffness_doubt(seen * factor, window)
    assert (line is not None) == doubted, line
    if doubted:
        assert "from the record's loading slope" in line


def test_a_fit_with_implausible_values_says_so_in_its_json_and_report(window):
    """A fit from the true set is doubted only when its values are outside the ranges: the
    doubts travel with the result (``RSFDetails.doubts``) into the JSON and the report."""
    res = rsf.fit_rsf([window], law="aging", stiffness=TRUE["k"])
    assert res.to_json()["doubts"] == [] and "implausible" not in res.report()
    fake = res.__class__(**{**res.__dict__, "values": {**res.values, "a": 0.3, "Dc": 0.01}})
    assert len(fake.to_json()["doubts"]) == 2
    assert "a = 0.3 is implausible" in fake.report() and "Dc = 0.01 µm is implausible" in fake.report()


@pytest.mark.slow
def test_the_p655_steps_show_the_apparatus_stiffness():
    """Real data: the recipe-reduced p655 record's 22.9 → 229 (up) and 229 → 20.4 µm/s (down)
    steps (docs/rsf.md §7) at 1 kHz show a loading slope within a factor 2 of the stiffness
    the p655 fits take as known, the lab's 1.6e-3 /µm (docs/rsf.md §1 and §7)."""
    import os

    from stzlab import data
    from stzlab.data import reduce

    root = os.path.join(os.path.dirname(__file__), "..", "..", "data", "p655")
    raw = data.read(os.path.join(root, "p655intact100l"))
    table = reduce.apply(raw, reduce.load_recipe(os.path.join(root, "p655_recipe.toml")))
    for span in ((3079.6, 3086.5), (3082.2, 3096.9)):
        seen = rsf_plausible.loading_stiffness(steps.window_from_table(table, time=span))
        assert 1.6e-3 / 2 <= seen <= 1.6e-3 * 2, (span, seen)
