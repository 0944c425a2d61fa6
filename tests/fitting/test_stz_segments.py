"""fitting.stz_segments: a record with several loadings split where its load-point velocity
changes by more than 10 % (or, asked, at the steps of its normal stress), each step's
transient left out, each segment its own record side; the joint residual is the segments'
concatenated, and a segment the set does not describe is a doubt in words."""

import math
import pathlib
import sys

import numpy as np
import pandas as pd
import pytest
from scipy.stats import chi2

from stzlab.errors import FitError, ParameterError
from stzlab.fitting import stz, stz_checks, stz_objective, stz_segments
from stzlab.fitting.stz_record import LOADING_SPREAD, JointRecord
from stzlab.integrate import simulate
from stzlab.loading import constant_rate, normal_stress_steps, velocity_steps
from stzlab.model.presets import load_params

NOISE = 2e-3  # MPa, load-cell noise added to every record


def _lab(res, seed):
    tb = res.table()
    tb["shear_stress"] += np.random.default_rng(seed).normal(0.0, NOISE, len(tb))
    return tb


def _kinematic(v_of_t, p_of_t, duration=300.0):
    """A table whose lp_disp integrates v_of_t [µm/s] exactly and whose normal stress is
    p_of_t [MPa]; the shear stress a constant friction of 0.5 (the segmentation reads lp_disp
    and normal stress only)."""
    t = np.arange(0.0, duration + 1e-9, 0.1)
    v = v_of_t(t)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    p = p_of_t(t)
    return pd.DataFrame({"time": t, "shear_stress": 0.5 * p, "normal_stress": p, "lp_disp": x})


@pytest.mark.parametrize("ratio, n", [(1.0, 1), (1.0 + 0.8 * LOADING_SPREAD, 1), (1.0 + 1.2 * LOADING_SPREAD, 2)])
def test_the_record_is_split_where_its_velocity_changes_by_more_than_the_loading_spread(ratio, n):
    """5 µm/s, then 5 x ratio from 150 s: one loading below a 10 % change, two above it (a
    threshold raised tenfold would make the 12 % change one loading)."""
    tb = _kinematic(lambda t: np.where(t < 150.0, 5.0, 5.0 * ratio), lambda t: np.full(t.size, 8.0))
    windows = stz_segments.loading_windows(tb)
    assert len(windows) == n
    if n == 2:
        (a, b) = windows
        assert a.t_start == 0.0 and abs(a.t_end - 150.0) <= 0.1 and abs(b.t_start - 150.0) <= 0.1
        assert abs(a.velocity - 5.0) < 1e-6 and abs(b.velocity - 5.0 * ratio) < 1e-6
        assert (a.after_step, b.after_step) == (False, True) and a.p == b.p == 8.0


def test_normal_stress_plateaus_split_the_record_only_when_asked():
    tb = _kinematic(lambda t: np.full(t.size, 5.81), lambda t: np.where(t < 150.0, 8.0, 6.0))
    assert len(stz_segments.loading_windows(tb)) == 1  # the caller's refusal of a changing stress stays
    a, b = stz_segments.loading_windows(tb, segment_by="normal_stress")
    assert (a.p, b.p) == (8.0, 6.0) and (a.after_step, b.after_step) == (False, True)
    assert a.t_end < 150.0 < b.t_start < 155.0  # the step itself is in neither
    with pytest.raises(ParameterError, match="segments by normal_stress"):
        stz_segments.loading_windows(tb, segment_by="layer_thickness")
    with pytest.raises(ParameterError, match="leave --normal-stress out"):
        stz_segments.loading_windows(tb, normal_stress=8.0, segment_by="normal_stress")


@pytest.fixture(scope="module")
def truth():
    return load_params("glass-beads-8mpa")


@pytest.fixture(scope="module")
def stepped(truth):
    """stzlab's solver: 150 s at 5.0 µm/s, then 150 s at 5.81 µm/s, 8 MPa, 10 Hz, 2 kPa noise."""
    res = simulate(truth, velocity_steps(velocities=[5.0, 5.81], durations=[150.0, 150.0], normal_stress=8.0), dt=0.1)
    return _lab(res, 3)


def test_each_segment_is_its_own_record_after_the_transient_of_its_step(stepped):
    windows = stz_segments.loading_windows(stepped)
    segs = stz_segments.segments_of(stepped, windows)
    assert [s.skipped for s in segs] == ["", ""]
    a, b = (s.record for s in segs)
    assert abs(a.velocity - 5.0) < 1e-3 and abs(b.velocity - 5.81) < 1e-3 and a.p == b.p == 8.0
    # the second segment starts one median recurrence of its own events after the step
    on = b.catalogue["t_onset"].to_numpy(float)
    assert segs[1].t_start - windows[1].t_start == pytest.approx(b.stats["recurrence"], rel=0.1)
    assert on[0] >= segs[1].t_start
    # each side is whitened by its own scatter: the slower loading recurs more slowly
    assert a.stats["recurrence"] > b.stats["recurrence"] * 1.05


def test_a_segment_too_short_is_listed_as_skipped_with_its_reason(truth):
    res = simulate(truth, velocity_steps(velocities=[5.0, 5.81], durations=[150.0, 25.0], normal_stress=8.0), dt=0.1)
    tb = _lab(res, 4)
    segs = stz_segments.segments_of(tb, stz_segments.loading_windows(tb))
    assert segs[0].skipped == "" and "slip event" in segs[1].skipped
    joint = stz_segments.joint_of(segs)
    assert len(joint.records) == 1
    with pytest.raises(FitError, match="none of the record's 1 loading segments"):
        stz_segments.joint_of(segs[1:])


def test_two_segments_of_the_same_loading_give_twice_the_residuals_and_the_same_chi_square(truth):
    """Two halves of one 600 s run at 5.81 µm/s: the joint residual is the halves' in turn, and
    at the truth both halves are noise (chi-square per residual about 1, within 5 of its
    standard deviations sqrt(2/n)). Each half has about 30 cycles: with 10 (120 s) the
    covariance of the stacked cycle is estimated from too few and the truth's chi-square per
    residual is 3-5 (docs/rsf.md §6)."""
    res = simulate(truth, constant_rate(velocity=5.81, normal_stress=8.0, duration=600.0), dt=0.1)
    tb = _lab(res, 5)
    halves = [tb[(tb.time >= a) & (tb.time < a + 300.0)].reset_index(drop=True) for a in (0.0, 300.0)]
    recs = [stz.without_thickness(stz.record_of(h, waveform=True)) for h in halves]
    joint = JointRecord(tuple(recs), ("first", "second"), 0)
    assert stz.n_residuals(joint) == sum(stz.n_residuals(r) for r in recs) == 2 * stz.n_residuals(recs[0])
    r = stz_objective.trial_residual(truth, joint)
    parts = [stz_objective.trial_residual(truth, rec) for rec in recs]
    assert np.array_equal(r, np.concatenate(parts))
    for part in [r, *parts]:
        n = len(part)
        assert abs(stz_objective.chisqr(part) / n - 1.0) < 5 * math.sqrt(2.0 / n)


def test_a_failed_segment_fails_the_joint_set(truth, stepped):
    joint = stz_segments.joint_of(stz_segments.segments_of(stepped, stz_segments.loading_windows(stepped)))
    steady = truth.replace(r0=truth.r0 * 50)  # slides steadily: no event at either loading
    r = stz_objective.trial_residual(steady, joint)
    assert len(r) == stz.n_residuals(joint) and stz_objective.is_failed(r)


def test_a_segment_whose_chi_square_is_improbable_is_a_doubt_in_words():
    """Residuals drawn as noise (chi-square per residual 1) for a long segment, and twice as
    large for a short one: the short one is improbable (probability < P_REJECT), the joint
    chi-square is not, and the doubt names the segment."""
    rng = np.random.default_rng(0)
    segs = [
        stz_segments.Segment("5 µm/s, 8 MPa", 0.0, 150.0, 5.0, 8.0, 12, object()),
        stz_segments.Segment("8 µm/s, 8 MPa", 150.0, 300.0, 8.0, 8.0, 15, object()),
        stz_segments.Segment("0 µm/s, 8 MPa", 300.0, 400.0, 0.0, 8.0, skipped="a hold (the load point rests)"),
    ]
    sizes = (3000, 60)
    joint = JointRecord(tuple(_FakeRecord(n) for n in sizes), ("a", "b"), 0)
    residual = np.concatenate([rng.normal(0, 1, sizes[0]), rng.normal(0, 2, sizes[1])])
    dof = len(residual) - 4
    rejected = stz_checks.rejection(float(np.sum(residual**2)), dof)
    assert rejected == ""
    blocks, doubts = stz_segments.segment_blocks(segs, joint, residual, 4, rejected)
    assert [b["used"] for b in blocks] == [True, True, False] and blocks[2]["skipped"].startswith("a hold")
    assert sum(b["dof"] for b in blocks if b["used"]) == pytest.approx(dof)
    assert blocks[1]["probability"] == pytest.approx(chi2.sf(blocks[1]["chisqr"], blocks[1]["dof"]))
    assert blocks[0]["probability"] > stz_checks.P_REJECT > blocks[1]["probability"]
    assert len(doubts) == 1 and doubts[0].startswith("the set does not describe the 8 µm/s, 8 MPa segment")
    # when the joint chi-square is itself rejected, that rejection is the doubt
    assert stz_segments.segment_blocks(segs, joint, residual, 4, "rejected")[1] == []


def test_a_segment_with_few_residuals_per_parameter_has_no_test_of_its_own():
    """An events-objective segment (6 statistics, 4 varied) four times the noise is no doubt:
    the share of the dof is too rough for a probability there; a waveform segment (85
    residuals: 80 grid points and 5 statistics) as far off is one."""
    rng = np.random.default_rng(1)
    segs = [stz_segments.Segment(n, 0.0, 1.0, 5.0, 8.0, 10, object()) for n in ("a", "b")]
    for n_b, tested in ((6, False), (85, True)):
        joint = JointRecord((_FakeRecord(4000), _FakeRecord(n_b)), ("a", "b"), 0)
        residual = np.concatenate([rng.normal(0, 1, 4000), rng.normal(0, 4, n_b)])
        blocks, doubts = stz_segments.segment_blocks(segs, joint, residual, 4, "")
        assert np.isnan(blocks[1]["probability"]) != tested and (len(doubts) == 1) == tested, (n_b, doubts)


def test_a_segment_from_another_set_is_the_one_the_set_does_not_describe(truth):
    """Two 300 s records at 5.81 µm/s and 8 MPa, the first from the truth, the second from
    another set (mu2 0.25, r0 2.1e-3): at the truth the first segment is noise, the second
    improbable."""
    other = truth.replace(mu2=0.25, r0=2.1e-3)
    load = constant_rate(velocity=5.81, normal_stress=8.0, duration=300.0)
    recs = [
        stz.without_thickness(stz.record_of(_lab(simulate(p, load, dt=0.1), 7), waveform=True)) for p in (truth, other)
    ]
    joint = JointRecord(tuple(recs), ("truth", "other"), 0)
    segs = [stz_segments.Segment(n, 0.0, 300.0, 5.81, 8.0, len(r.catalogue), r) for n, r in zip(joint.labels, recs)]
    residual = stz_objective.trial_residual(truth, joint)
    blocks, _ = stz_segments.segment_blocks(segs, joint, residual, 4, "")
    assert blocks[0]["probability"] > stz_checks.P_REJECT > blocks[1]["probability"]
    assert blocks[1]["redchi"] > 10 * blocks[0]["redchi"]


class _FakeRecord:
    """A record side with ``n`` residuals (statistics only)."""

    def __init__(self, n):
        self.target, self.stats = None, dict.fromkeys(range(n), 0.0)


def test_the_joint_out_of_sample_loadings_lie_beyond_the_fitted_range(stepped):
    joint = stz_segments.joint_of(stz_segments.segments_of(stepped, stz_segments.loading_windows(stepped)))
    loads = {ld.label: ld for ld in stz_segments.joint_loadings(joint)}
    step = stz_checks.VELOCITY_STEP
    assert loads["v -15%"].velocity == pytest.approx(5.0 * (1 - step), rel=1e-3)
    assert loads["v +15%"].velocity == pytest.approx(5.81 * (1 + step), rel=1e-3)
    assert {ld.p for ld in loads.values()} == {8.0, 8.0 - stz_checks.NORMAL_STEP_MPA, 8.0 + stz_checks.NORMAL_STEP_MPA}


def test_a_stepped_normal_stress_record_is_segmented_by_its_plateaus(truth):
    res = simulate(truth, normal_stress_steps(normal_stresses=[8.0, 6.0], durations=[150.0, 150.0], velocity=5.81))
    tb = _lab(res, 6)
    with pytest.raises(FitError, match="--segment-by normal_stress"):
        stz.record_of(tb)
    segs = stz_segments.segments_of(
        tb, stz_segments.loading_windows(tb, segment_by="normal_stress"), segment_by="normal_stress"
    )
    assert [s.skipped for s in segs] == ["", ""]
    assert [s.record.p for s in segs] == pytest.approx([8.0, 6.0], abs=0.01)


def test_the_pointwise_objective_refuses_a_record_of_several_loadings(stepped):
    with pytest.raises(FitError, match="the pointwise objective fits one"):
        stz.fit_stz(stepped, objective="pointwise", jobs=1)


# --- the joint fit against an independent solver (slow) ---------------------------------
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "benchmarks"))


@pytest.mark.slow
def test_the_joint_fit_recovers_the_set_of_an_independent_two_velocity_record():
    """The paper's equations integrated again (benchmarks/independent_stz.py, scipy BDF at rtol
    1e-10), 300 s at 5.0 then 300 s at 5.81 µm/s, 8 MPa, 10 Hz, 2 kPa noise, from a set that
    stick-slips at both: one set fitted to both segments recovers it within 3 sigma."""
    import independent_stz

    truth = load_params("glass-beads-8mpa").replace(mu2=0.25, r0=2.1e-3)
    tb = independent_stz.stepped_record(truth, [(5.0, 8.0, 300.0), (5.81, 8.0, 300.0)], seed=21)
    notes = []
    fit = stz.fit_stz(tb, load_params("table1"), note=notes.append)  # the default budget (it took 95)
    doc = fit.to_json()
    assert len(notes) == 1 and "2 loadings" in notes[0]
    segs = doc["segments"]
    assert [s["used"] for s in segs] == [True, True]
    assert doc["n_residuals"] == sum(s["n_residuals"] for s in segs)
    assert doc["dof"] == doc["n_residuals"] - doc["n_varied"]
    assert doc["chisqr"] == pytest.approx(sum(s["chisqr"] for s in segs), rel=1e-9)
    for name in ("mu1", "mu2", "G0", "r0"):
        got = doc["params"][name]
        assert abs(got["value"] - getattr(truth, name)) < 3 * got["stderr"], name


def test_a_segment_with_too_few_cycles_for_a_calibrated_chi_square_is_not_tested():
    """The improbable short segment of the test above, stacking CALIBRATED_CYCLES - 1 cycles: no
    doubt (its chi-square is not calibrated); with CALIBRATED_CYCLES cycles: the doubt."""
    from types import SimpleNamespace

    rng = np.random.default_rng(0)
    segs = [
        stz_segments.Segment("5 µm/s, 8 MPa", 0.0, 150.0, 5.0, 8.0, 12, object()),
        stz_segments.Segment("8 µm/s, 8 MPa", 150.0, 300.0, 8.0, 8.0, 15, object()),
    ]
    residual = np.concatenate([rng.normal(0, 1, 3000), rng.normal(0, 2, 60)])
    for cycles, expected in ((stz_checks.CALIBRATED_CYCLES - 1, 0), (stz_checks.CALIBRATED_CYCLES, 1)):
        short = _FakeRecord(60)
        short.target = SimpleNamespace(stack=SimpleNamespace(n=cycles, tau=np.zeros(0)))  # 60 residuals: statistics
        joint = JointRecord((_FakeRecord(3000), short), ("a", "b"), 0)
        assert len(stz_segments.segment_blocks(segs, joint, residual, 4, "")[1]) == expected
