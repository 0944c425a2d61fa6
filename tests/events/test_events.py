"""Tests of stzlab.events: the slip-event detector, catalogues, summaries, group statistics
and the ``stzlab events`` command.

Truth comes from (a) synthetic saw-tooth records built here with known onsets, drops,
dilation and slip, (b) noise-free STZ simulations and their model-native events
(``res.events``), (c) the published NIED FB03-087 catalogue and (d) the real p655 record.
"""

import json
import math
import pathlib
import statistics

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stzlab import data as stz_data
from stzlab import events
from stzlab import integrate as solve
from stzlab.data import reduce
from stzlab.errors import DataError, ParameterError
from stzlab.recordmeta import meta_of

ROOT = pathlib.Path(__file__).resolve().parents[2]
NIED = ROOT / "data" / "nied_fb03-087"
P655 = ROOT / "data" / "p655" / "p655intact100l"
P655_RECIPE = ROOT / "data" / "p655" / "p655_recipe.toml"

NOISE = 1e-3  # MPa, load-cell noise at 10 kHz
TROUGH = 4.5  # MPa
NORMAL = 8.0  # MPa
DUR = 3e-3  # s, duration of a synthetic drop
DILATION = 12.0  # µm per stick
CREEP = 1.0  # µm/s slip rate during the stick
V_LP = 5.0  # µm/s load-point velocity
COSEISMIC = 20.0  # µm slip per event


# --------------------------------------------------------------------------- synthetic truth


def stick_slip(t, onsets, drops, rng=None, noise=NOISE):
    """Saw-tooth record on times ``t`` with events at ``onsets`` [s] of size ``drops`` [MPa].

    Stick k (from the end of event k-1, or t[0], to onset k) loads as
    trough + drop_k (1.5 x - 0.5 x^2), x in [0, 1]: slope 1.5 drop/L at the start and
    0.5 drop/L at the peak (a sharp corner), drop_k/L_k at the stick's centre. A drop is a
    half-cosine of DUR s. Thickness dilates linearly by DILATION over each stick and
    compacts by the same in each drop; slip creeps at CREEP during sticks and jumps by
    COSEISMIC (half-cosine) in each drop; lp_disp = V_LP t. After the last event the
    record keeps loading. Gaussian noise: ``noise`` MPa on stress and normal stress, 0.05
    µm on thickness, 0.01 µm on slip.
    """
    onsets, drops = np.asarray(onsets, float), np.asarray(drops, float)
    ends = onsets + DUR
    n = onsets.size
    starts = np.concatenate(([t[0]], ends[:-1], [ends[-1]]))
    length = np.concatenate((onsets - starts[:-1], [np.mean(onsets - starts[:-1])]))
    size = np.concatenate((drops, [np.mean(drops)]))
    k = np.searchsorted(onsets, t, side="right")  # onsets at or before t
    e = np.maximum(k - 1, 0)
    in_event = (k > 0) & (t < ends[e])
    x = np.clip((t - starts[k]) / length[k], 0.0, None)
    s = np.clip((t - onsets[e]) / DUR, 0.0, 1.0)
    down = (1 + np.cos(np.pi * s)) / 2  # 1 -> 0 through a drop
    tau = np.where(in_event, TROUGH + drops[e] * down, TROUGH + size[k] * (1.5 * x - 0.5 * x * x))
    h = 4000.0 + DILATION * np.where(in_event, down, np.minimum(x, 1.0))
    cycle = CREEP * length[:n] + COSEISMIC  # slip per complete cycle
    base = np.concatenate(([0.0], np.cumsum(cycle)))  # slip at the start of stick k
    stick_slip_ = base[k] + CREEP * (t - starts[k])
    event_slip = base[e] + CREEP * length[e] + COSEISMIC * (1 - down)
    slip = np.where(in_event, event_slip, stick_slip_)
    rng = rng or np.random.default_rng(0)
    noisy = noise > 0
    table = pd.DataFrame(
        {
            "time": t,
            "shear_stress": tau + (rng.normal(0, noise, t.size) if noisy else 0),
            "normal_stress": NORMAL + (rng.normal(0, noise, t.size) if noisy else 0),
            "layer_thickness": h + (rng.normal(0, 0.05, t.size) if noisy else 0),
            "slip": slip + (rng.normal(0, 0.01, t.size) if noisy else 0),
            "lp_disp": V_LP * t,
        }
    )
    table["mu"] = table.shear_stress / table.normal_stress
    truth = pd.DataFrame({"t_onset": onsets, "t_end": ends, "stress_drop": drops, "loading_slope": drops / length[:n]})
    return table, truth


ONSETS = [5.0, 15.05, 26.85, 35.42, 47.22]
DROPS = [0.55, 0.42, 0.46, 0.31, 0.53]


def nonuniform_grid(t0, t1, rng, dt_min=1e-4, dt_max=1.9e-3):
    """Irregular sampling: intervals uniform in [dt_min, dt_max] s."""
    steps = rng.uniform(dt_min, dt_max, int(2 * (t1 - t0) / (dt_min + dt_max)) + 10)
    t = t0 + np.concatenate(([0.0], np.cumsum(steps)))
    return t[t <= t1]


@pytest.fixture(scope="module")
def record_10khz():
    return stick_slip(np.arange(0.0, 55.0, 1e-4), ONSETS, DROPS, np.random.default_rng(1))


def _match(cat, truth, tol):
    """Index of the detected event nearest each true onset; asserts one within ``tol`` s."""
    assert len(cat) == len(truth), (len(cat), len(truth))
    err = np.abs(cat.t_onset.to_numpy() - truth.t_onset.to_numpy())
    assert np.all(err <= tol), err
    return err


# --------------------------------------------------------------------------- detector


def test_synthetic_10khz_onsets_drops_and_derived_columns(record_10khz):
    table, truth = record_10khz
    cat = events.detect(table)
    _match(cat, truth, 1e-3)
    assert np.all(np.abs(cat.t_end - truth.t_end) <= 1e-3)
    np.testing.assert_allclose(cat.stress_drop, truth.stress_drop, rtol=0.01)
    np.testing.assert_allclose(cat.shear_stress_trough, TROUGH, atol=3e-3)
    np.testing.assert_allclose(cat.duration, DUR, atol=1e-3)
    np.testing.assert_allclose(cat.recurrence[1:], np.diff(ONSETS), atol=1e-3)
    assert math.isnan(cat.recurrence[0])
    np.testing.assert_allclose(cat.thickness_drop, DILATION, rtol=0.02)
    assert math.isnan(cat.dilation_before[0])
    np.testing.assert_allclose(cat.dilation_before[1:], DILATION, rtol=0.02)
    np.testing.assert_allclose(cat.mu_peak, (TROUGH + truth.stress_drop) / NORMAL, rtol=2e-3)
    np.testing.assert_allclose(cat.mu_drop, truth.stress_drop / NORMAL, rtol=0.01)
    np.testing.assert_allclose(cat.loading_slope, truth.loading_slope, rtol=0.02)
    np.testing.assert_allclose(cat.slip, COSEISMIC, rtol=0.02)
    # half-cosine slip: peak rate COSEISMIC pi / (2 DUR); the 1 ms triangle smoothing lowers
    # it by sinc^2(1/6) = 0.91
    peak = COSEISMIC * np.pi / (2 * DUR)
    assert np.all((cat.peak_slip_rate > 0.85 * peak) & (cat.peak_slip_rate <= 1.01 * peak))
    assert meta_of(cat).aseismic_fraction == pytest.approx(CREEP / V_LP, rel=0.01)
    assert meta_of(cat).normal_stress == pytest.approx(NORMAL, abs=1e-3)
    assert meta_of(cat).slip_source.startswith("slip")


def test_defaults_derive_from_the_noise(record_10khz):
    table, _ = record_10khz
    sigma = events.noise_level(table.time, table.shear_stress)
    assert sigma == pytest.approx(NOISE, rel=0.03)
    cfg = meta_of(events.detect(table)).settings
    assert cfg["noise"] == pytest.approx(sigma, rel=0.02)  # from the sampled blocks
    assert cfg["min_drop"] == pytest.approx(10 * sigma, rel=0.02)
    assert cfg["smooth"] == pytest.approx(1e-3)  # 10 x the 0.1 ms sampling interval
    assert cfg["min_separation"] == 0.0  # distinct drops stay distinct unless asked
    # the stick loads at 1.5 drop/L falling linearly to 0.5 drop/L: its median rate lies in
    # between for every stick
    slopes = np.asarray(DROPS) / np.diff(np.concatenate(([0.0], ONSETS)))
    assert 0.5 * slopes.min() < cfg["loading_rate"] < 1.5 * slopes.max()
    assert cfg["min_rate"] >= cfg["loading_rate"]


@pytest.mark.parametrize("grid", ["1khz", "nonuniform"])
def test_same_catalogue_at_other_sampling(record_10khz, grid):
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 55.0, 1e-3) if grid == "1khz" else nonuniform_grid(0.0, 55.0, rng)
    table, truth = stick_slip(t, ONSETS, DROPS, rng)
    if grid == "nonuniform":
        assert np.ptp(np.diff(t)) > 1e-3  # really irregular
        sigma = events.noise_level(table.time, table.shear_stress)
        assert sigma == pytest.approx(NOISE, rel=0.05)
    cat = events.detect(table)
    ref = events.detect(record_10khz[0])
    _match(cat, truth, 4e-3)
    np.testing.assert_allclose(cat.t_onset, ref.t_onset, atol=4e-3)
    np.testing.assert_allclose(cat.stress_drop, truth.stress_drop, rtol=0.02)
    np.testing.assert_allclose(cat.thickness_drop, DILATION, rtol=0.05)


def test_same_catalogue_with_fixed_settings_on_any_grid():
    """With the same physical settings the grids give the same events."""
    rng = np.random.default_rng(3)
    fixed = {"smooth": 2e-3, "min_drop": 0.05, "min_rate": 5.0}
    cats = []
    for t in (np.arange(0, 40, 1e-4), np.arange(0, 40, 1e-3), nonuniform_grid(0, 40, rng)):
        table, truth = stick_slip(t, ONSETS[:3], DROPS[:3], rng)
        cats.append(events.detect(table, **fixed))
        assert meta_of(cats[-1]).settings["smooth"] == 2e-3
    for cat in cats[1:]:
        np.testing.assert_allclose(cat.t_onset, cats[0].t_onset, atol=3e-3)
        np.testing.assert_allclose(cat.stress_drop, cats[0].stress_drop, rtol=0.02)


def test_noise_alone_gives_no_events():
    rng = np.random.default_rng(11)
    t = np.arange(0.0, 30.0, 1e-4)
    table = pd.DataFrame({"time": t, "shear_stress": 3.0 + 0.05 * t + rng.normal(0, NOISE, t.size)})
    cat = events.detect(table)
    assert len(cat) == 0
    assert events.summarize(cat)["n_events"] == 0
    assert list(cat.columns) == list(events.CATALOG_COLUMNS)


def test_spikes_are_not_events(record_10khz):
    """Up-and-back glitches of 1 and 15 samples (both signs) leave the catalogue unchanged."""
    table, truth = record_10khz
    spiky = table.copy()
    tau = spiky.shear_stress.to_numpy().copy()
    for at, width, size in [(9.0, 1, 0.8), (12.0, 15, 0.6), (20.0, 1, -0.8), (31.0, 15, -0.6), (42.0, 3, 2.0)]:
        i = int(at / 1e-4)
        tau[i : i + width] += size
    spiky["shear_stress"] = tau
    cat = events.detect(spiky)
    _match(cat, truth, 1e-3)
    np.testing.assert_allclose(cat.stress_drop, truth.stress_drop, rtol=0.01)
    # the glitch test is what rejects them: switched off, the spikes' falls are events
    loose = events.detect(spiky, glitch_fraction=1e9)
    assert len(loose) > len(truth)


@pytest.fixture(scope="module")
def small_record():
    t = np.arange(0.0, 40.0, 1e-3)
    return stick_slip(t, ONSETS[:3], DROPS[:3], np.random.default_rng(8))[0][["time", "shear_stress"]]


@settings(max_examples=15, deadline=None)
@given(shift=st.floats(-1e3, 1e3), scale=st.floats(0.1, 10.0), offset=st.floats(-50.0, 50.0))
def test_catalogue_follows_time_shift_and_stress_scale(small_record, shift, scale, offset):
    """Defaults derive from the record, so t -> t + shift, tau -> scale tau + offset moves
    onsets by shift and scales drops and slopes by scale, and nothing else."""
    ref = events.detect(small_record)
    moved = small_record.assign(time=small_record.time + shift, shear_stress=scale * small_record.shear_stress + offset)
    cat = events.detect(moved)
    assert len(cat) == len(ref) == 3
    np.testing.assert_allclose(cat.t_onset, ref.t_onset + shift, atol=1e-9)
    np.testing.assert_allclose(cat.duration, ref.duration, atol=1e-9)
    np.testing.assert_allclose(cat.stress_drop, scale * ref.stress_drop, rtol=1e-6)
    # a shifted time grid can move one sample across a slope window's edge (edges fall on the
    # 1 ms grid here): one sample of ~10^4 in the fit changes the slope by ~1e-4
    np.testing.assert_allclose(cat.loading_slope, scale * ref.loading_slope, rtol=1e-3)


def test_slow_relaxation_is_not_an_event():
    """A 1 MPa exponential relaxation over seconds (a velocity step down) is not a slip."""
    rng = np.random.default_rng(5)
    t = np.arange(0.0, 30.0, 1e-3)
    tau = 10.0 - 1.0 * (1 - np.exp(-np.clip(t - 10.0, 0, None) / 2.0))
    table = pd.DataFrame({"time": t, "shear_stress": tau + rng.normal(0, NOISE, t.size)})
    assert len(events.detect(table)) == 0
    # the same drop within 5 ms is one
    fast = 10.0 - 1.0 * (1 - np.exp(-np.clip(t - 10.0, 0, None) / 2e-3))
    cat = events.detect(table.assign(shear_stress=fast + rng.normal(0, NOISE, t.size)))
    assert len(cat) == 1 and cat.t_onset[0] == pytest.approx(10.0, abs=2e-3)
    assert cat.stress_drop[0] == pytest.approx(1.0, rel=0.01)


def test_min_drop_min_mu_drop_and_min_duration_select(record_10khz):
    table, truth = record_10khz
    assert len(events.detect(table, min_drop=0.45)) == int(np.sum(truth.stress_drop >= 0.45))
    big = events.detect(table, min_mu_drop=0.05)
    assert len(big) == int(np.sum(truth.stress_drop / NORMAL >= 0.05))
    assert len(events.detect(table, min_duration=0.01)) == 0


def test_events_cut_by_the_record_ends_are_left_out(record_10khz):
    """A record ending (or starting) inside a drop: that drop's size is unknown."""
    table, truth = record_10khz
    t = table.time
    cut = table[(t >= ONSETS[0] + 1e-3) & (t <= ONSETS[-1] + 1e-3)]
    cat = events.detect(cut.reset_index(drop=True))
    np.testing.assert_allclose(cat.t_onset, ONSETS[1:-1], atol=1e-3)


def test_stiffness_gives_elastic_corrected_slip():
    """Without a slip column, slip = delta lp_disp + stress_drop / stiffness."""
    t = np.arange(0.0, 40.0, 1e-4)
    table, truth = stick_slip(t, ONSETS[:3], DROPS[:3], np.random.default_rng(2))
    table = table.drop(columns=["slip"])
    plain = events.detect(table)
    assert meta_of(plain).slip_source.startswith("lp_disp")
    assert plain.peak_slip_rate.isna().all()
    np.testing.assert_allclose(plain.slip, V_LP * plain.duration, atol=0.02)
    k = 0.02  # MPa/µm
    cat = events.detect(table, stiffness=k)
    np.testing.assert_allclose(cat.slip, V_LP * cat.duration + truth.stress_drop / k, rtol=0.02)
    assert "stiffness 0.02" in meta_of(cat).slip_source


# --------------------------------------------------------------------------- simulations


@pytest.fixture(scope="module")
def simulated():
    """10 kHz output of the stick-slip preset at 8 MPa (3 events) and its native events."""
    from stzlab.loading import constant_rate
    from stzlab.model.presets import load_params

    res = solve.simulate(
        load_params("table1-r0x10"), constant_rate(velocity=5.0, normal_stress=8.0, duration=75.0), dt=1e-4
    )
    assert res.ok
    return res.table(), res.events


def _native_truth(table, native):
    t = table.time.to_numpy()

    def at(col, times):
        return np.interp(times, t, table[col].to_numpy())

    on, end = native.t_onset.to_numpy(), native.t_end.to_numpy()
    return pd.DataFrame(
        {
            "t_onset": on,
            "t_end": end,
            "stress_drop": at("shear_stress", on) - at("shear_stress", end),
            "thickness_drop": at("layer_thickness", on) - at("layer_thickness", end),
        }
    )


@pytest.mark.parametrize("grid", ["10khz", "1khz", "nonuniform", "noise-free"])
def test_simulated_truth(simulated, grid):
    """Noisy 10 kHz / 1 kHz / irregular logs of an STZ run give the model-native events."""
    clean, native = simulated
    truth = _native_truth(clean, native)
    assert len(truth) >= 3
    rng = np.random.default_rng(42)
    t = clean.time.to_numpy()
    if grid == "1khz":
        grid_t = t[::10]
    elif grid == "nonuniform":
        grid_t = nonuniform_grid(t[0], t[-1], rng)
    else:
        grid_t = t
    table = pd.DataFrame({c: np.interp(grid_t, t, clean[c].to_numpy()) for c in clean.columns})
    table["time"] = grid_t
    if grid != "noise-free":
        table["shear_stress"] += rng.normal(0, NOISE, grid_t.size)
        table["normal_stress"] += rng.normal(0, NOISE, grid_t.size)
        table["layer_thickness"] += rng.normal(0, 0.1, grid_t.size)
        table["mu"] = table.shear_stress / table.normal_stress
    cat = events.detect(table)
    tol = 2e-3 if grid in ("10khz", "noise-free") else 5e-3
    err = _match(cat, truth, tol)
    np.testing.assert_allclose(cat.t_end, truth.t_end, atol=tol)
    np.testing.assert_allclose(cat.stress_drop, truth.stress_drop, rtol=0.02)
    np.testing.assert_allclose(cat.thickness_drop, truth.thickness_drop, rtol=0.05)
    if grid == "noise-free":
        assert np.all(err <= 1e-3)
        np.testing.assert_allclose(cat.stress_drop, truth.stress_drop, rtol=1e-3)
        # the stick creeps: slip during sticks over lp displacement is a fraction in (0, 1)
        creep = meta_of(cat).aseismic_fraction
        on, end = truth.t_onset.to_numpy(), truth.t_end.to_numpy()
        slip = np.interp(on[1:], t, clean.slip) - np.interp(end[:-1], t, clean.slip)
        lp = np.interp(on[1:], t, clean.lp_disp) - np.interp(end[:-1], t, clean.lp_disp)
        assert creep == pytest.approx(slip.sum() / lp.sum(), rel=0.01)
        # peak slip rate vs the model's peak plastic rate: ratio to v/h times v = 5 µm/s;
        # the 1 ms smoothing takes ~5 % off this sharp peak, a 0.2 ms window ~1 %
        peak = native.peak_rate_ratio.to_numpy() * 5.0
        np.testing.assert_allclose(cat.peak_slip_rate, peak, rtol=0.07)
        fine = events.detect(table, smooth=2e-4)
        np.testing.assert_allclose(fine.peak_slip_rate, peak, rtol=0.02)


def test_adaptive_solver_output():
    """Adaptive solver steps (dt=None, strongly non-uniform) give the native events."""
    from stzlab.loading import constant_rate
    from stzlab.model.presets import load_params

    res = solve.simulate(
        load_params("table1-r0x10"), constant_rate(velocity=5.0, normal_stress=8.0, duration=52.0), dt=None
    )
    table = res.table()
    steps = np.diff(table.time)
    assert steps.max() / steps.min() > 100  # really adaptive
    truth = _native_truth(table, res.events)
    cat = events.detect(table)
    _match(cat, truth, 2e-3)
    np.testing.assert_allclose(cat.t_end, truth.t_end, atol=2e-3)
    np.testing.assert_allclose(cat.stress_drop, truth.stress_drop, rtol=0.01)
    np.testing.assert_allclose(cat.thickness_drop, truth.thickness_drop, rtol=0.02)


def test_model_recurrence_vs_normal_stress():
    """Fig. 8 from the model: grouped detected catalogues equal the native events' statistics."""
    from stzlab.loading import constant_rate
    from stzlab.model.presets import load_params

    cats, native = [], {}
    for p in (4.0, 6.0, 8.0):
        res = solve.simulate(load_params("table1-r0x10"), constant_rate(velocity=5.0, normal_stress=p, duration=110.0))
        cats.append(events.detect(res.table()))
        onsets = list(res.events.t_onset)
        native[p] = [b - a for a, b in zip(onsets, onsets[1:])]
    out = events.group_statistics(cats, by="normal_stress")
    assert list(out.normal_stress) == [4.0, 6.0, 8.0]
    for _, row in out.iterrows():
        intervals = native[row.normal_stress]
        assert row.n_events == len(intervals) + 1
        assert row.recurrence_mean == pytest.approx(statistics.fmean(intervals), abs=1e-3)


# --------------------------------------------------------------------------- real data


def _nied_catalogue():
    src = pd.read_csv(NIED / "Macroscopic_stats_FB03_087.csv")
    cat = events.make_catalogue(
        src["event_starttime[s]"],
        shear_stress_peak=src["macroshearstress_beforeevent[MPa]"],
        shear_stress_trough=src["macroshearstress_afterevent[MPa]"],
        slip=1e3 * src["slip_mean[mm]"],
    )
    return src, cat


def test_nied_catalogue_statistics():
    """The published FB03-087 catalogue through the same catalogue functions."""
    src, cat = _nied_catalogue()
    summary = events.summarize(cat)
    times = sorted(src["event_starttime[s]"])
    intervals = [b - a for a, b in zip(times, times[1:])]
    drops = list(src["macroshearstress_drop[MPa]"])
    assert summary["n_events"] == 56
    assert summary["recurrence_mean"] == pytest.approx(statistics.fmean(intervals), rel=1e-12)
    assert summary["recurrence_std"] == pytest.approx(statistics.stdev(intervals), rel=1e-12)
    assert summary["recurrence_cv"] == pytest.approx(
        statistics.stdev(intervals) / statistics.fmean(intervals), rel=1e-12
    )
    # our drop = before - after must equal the published drop column
    np.testing.assert_allclose(cat.stress_drop, src["macroshearstress_drop[MPa]"], atol=1e-12)
    assert summary["stress_drop_mean"] == pytest.approx(statistics.fmean(drops), rel=1e-12)
    assert summary["stress_drop_std"] == pytest.approx(statistics.stdev(drops), rel=1e-12)
    # numbers stated in the catalogue's README (PROVENANCE.md)
    assert min(intervals) == pytest.approx(1.15, abs=0.01)
    assert max(intervals) == pytest.approx(9.8, abs=0.05)
    assert statistics.median(intervals) == pytest.approx(3.6, abs=0.05)
    assert cat.stress_drop.min() == pytest.approx(0.014, abs=5e-4)
    assert cat.stress_drop.max() == pytest.approx(0.055, abs=5e-4)
    assert math.isnan(summary["thickness_drop_mean"])  # no thickness in that catalogue


def test_nied_mainshock_times_follow_the_start_times():
    """The second file's main-shock times lag the start times by 0.037-0.133 s (README)."""
    src, cat = _nied_catalogue()
    shocks = np.loadtxt(NIED / "FB03_087_mainshock_times.csv")
    lag = shocks - cat.t_onset.to_numpy()
    assert lag.min() == pytest.approx(0.037, abs=1e-3)
    assert lag.max() == pytest.approx(0.133, abs=1e-3)
    shifted = events.summarize(events.make_catalogue(shocks))
    assert shifted["recurrence_mean"] == pytest.approx((shocks[-1] - shocks[0]) / (len(shocks) - 1), rel=1e-12)


# --------------------------------------------------------------------------- p655

P655_SPIKE_ROWS = (4075, 4089)  # raw rows of the spike (data/p655/PROVENANCE.md)
P655_SHARED = ROOT.parent / "shared" / "data" / "psu_biax_p655_pylook" / "p655intact100l"


def _p655_reduced():
    """The bundled p655 record with canonical columns (stzlab.data.read + its recipe)."""
    raw = stz_data.read(P655)
    return raw.time.to_numpy(), reduce.apply(raw, reduce.load_recipe(P655_RECIPE))


def _p655_calibrated():
    """The raw p655 look file (spike kept) calibrated with the gains in its provenance:
    big-endian float32, 5 columns column-major after a 2724-byte header; time = cumulative
    sample periods / 1e4; shear and lp zeroed at row 1459, normal stress at row 42."""
    path = P655 if P655.exists() else P655_SHARED
    if not path.exists():
        pytest.skip("p655intact100l not available")
    buf = path.read_bytes()
    rows = int(np.frombuffer(buf[20:24], dtype=">i4")[0])
    col = np.frombuffer(buf[2724:], dtype=">f4").reshape(5, rows).astype(float)
    t = np.cumsum(col[0]) / 1e4
    shear = col[2] * 1.597778959e-3
    normal = col[4] * 3.31712805707e-3
    lp = col[1] * 0.076472
    return t, pd.DataFrame(
        {"time": t, "shear_stress": shear - shear[1459], "normal_stress": normal - normal[42], "lp_disp": lp - lp[1459]}
    )


def _assert_no_false_events(raw_time, table, cat):
    """No event at the spike, few events, each where the stress really falls fast: the load
    point decelerates hard (a velocity step down) or the sample is being unloaded."""
    t, lp, sn = table.time.to_numpy(), table.lp_disp.to_numpy(), table.normal_stress.to_numpy()
    spike = raw_time[list(P655_SPIKE_ROWS)]
    assert len(cat) <= 5
    for on, end in zip(cat.t_onset, cat.t_end):
        assert not (on <= spike[1] + 1 and end >= spike[0] - 1), "event at the spike"
        v_before = (np.interp(on - 1, t, lp) - np.interp(on - 10, t, lp)) / 9
        # the load point decelerates during the drop or within the second after it
        v_after = (np.interp(end + 1, t, lp) - np.interp(on, t, lp)) / (end + 1 - on)
        unloading = np.interp(on - 5, t, sn) - np.interp(end + 5, t, sn) > 1.0
        assert unloading or v_after < 0.5 * v_before, (on, v_before, v_after)


def test_p655_no_false_events():
    """Reduced p655 (stable sliding, velocity steps): no false events."""
    raw_time, table = _p655_reduced()
    _assert_no_false_events(raw_time, table, events.detect(table))


def test_p655_raw_spike_is_rejected_and_sliding_gives_no_events():
    """Calibrated raw p655 with its 26 MPa up-and-back spike still in."""
    raw_time, table = _p655_calibrated()
    cat = events.detect(table)
    _assert_no_false_events(raw_time, table, cat)
    # stable sliding at 75 MPa with velocity steps: nothing but the 1 MPa drop at 3093.3 s,
    # where the load point steps down from ~220 to ~50 µm/s (checked above: it decelerates)
    early = cat.t_onset[cat.t_onset < 3800.0].to_numpy()
    assert early.size <= 1 and np.all(np.abs(early - 3093.3) < 0.1)
    # the spike's fall is a candidate: without the glitch test it becomes an event
    loose = events.detect(table, glitch_fraction=1e9)
    spike = raw_time[list(P655_SPIKE_ROWS)]
    hit = loose[(loose.t_onset > spike[0] - 1) & (loose.t_onset < spike[1] + 1)]
    assert len(hit) == 1 and hit.stress_drop.iloc[0] > 20.0


# --------------------------------------------------------------------------- statistics


def test_group_statistics_against_independent_values():
    """Two records at 4 MPa and one at 8 MPa: pooled recurrence and drops per group."""
    rng = np.random.default_rng(9)
    t = np.arange(0.0, 40.0, 5e-4)
    specs = {
        4.0: [([4, 14, 26], [0.2, 0.3, 0.25]), ([6, 13, 22, 33], [0.2, 0.2, 0.3, 0.3])],
        8.0: [([5, 20, 34], [0.5, 0.6, 0.55])],
    }
    cats, expect = [], {}
    for sn, recs in specs.items():
        intervals, drops = [], []
        for onsets, sizes in recs:
            table, _ = stick_slip(t, onsets, sizes, rng)
            table["normal_stress"] = sn + rng.normal(0, 1e-3, t.size)
            cats.append(events.detect(table))
            intervals += [float(b - a) for a, b in zip(onsets, onsets[1:])]
            drops += sizes
        expect[sn] = (
            len(recs),
            statistics.fmean(intervals),
            statistics.stdev(intervals),
            statistics.fmean(drops),
            statistics.stdev(drops),
            len(drops),
        )
    out = events.group_statistics(cats, by="normal_stress")
    assert list(out.normal_stress) == [4.0, 8.0]
    for _, row in out.iterrows():
        n_rec, rec_m, rec_s, drop_m, drop_s, n_ev = expect[row.normal_stress]
        assert row.n_records == n_rec and row.n_events == n_ev
        assert row.recurrence_mean == pytest.approx(rec_m, abs=2e-3)
        assert row.recurrence_std == pytest.approx(rec_s, abs=2e-3)
        assert row.recurrence_cv == pytest.approx(rec_s / rec_m, rel=1e-2)
        assert row.stress_drop_mean == pytest.approx(drop_m, rel=0.01)
        assert row.stress_drop_std == pytest.approx(drop_s, rel=0.05)


def test_summary_keys_and_json_render_nan_as_null(record_10khz):
    cat = events.detect(record_10khz[0])
    doc = events.to_json_dict(cat)
    assert tuple(doc["summary"]) == events.SUMMARY_KEYS
    assert all(tuple(e) == tuple(events.CATALOG_COLUMNS) for e in doc["events"])
    assert doc["events"][0]["recurrence"] is None and doc["events"][0]["dilation_before"] is None
    text = json.dumps(doc, allow_nan=False)  # raises on NaN
    back = json.loads(text)
    assert back["summary"]["n_events"] == len(cat)
    mu_trough = (cat.mu_peak - cat.mu_drop).mean()
    assert back["summary"]["mu_trough_mean"] == pytest.approx(mu_trough)
    assert back["summary"]["stress_drop_std"] == pytest.approx(statistics.stdev(cat.stress_drop))


def test_json_settings_reproduce_the_catalogue(record_10khz):
    """The settings in the JSON (defaults derived from the record included) are the ones
    the detection used: passed back explicitly they give the same events."""
    cat = events.detect(record_10khz[0])
    doc = json.loads(json.dumps(events.to_json_dict(cat), allow_nan=False))
    given = {
        k: v
        for k, v in doc["settings"].items()
        if k
        in (
            "min_drop",
            "min_mu_drop",
            "min_rate",
            "min_duration",
            "max_duration",
            "min_separation",
            "smooth",
            "glitch_window",
            "glitch_fraction",
            "stiffness",
        )
    }
    assert given["min_drop"] > 0 and given["min_rate"] > 0 and doc["settings"]["noise"] > 0
    again = events.detect(record_10khz[0], slope_window=tuple(doc["settings"]["slope_window"]), **given)
    assert events.to_json_dict(again)["events"] == doc["events"]


def test_make_catalogue_derives_and_sorts():
    cat = events.make_catalogue(
        [3.0, 1.0, 2.5], t_end=[3.1, 1.2, 2.6], shear_stress_peak=[5.0, 6.0, 5.5], shear_stress_trough=[4.0, 4.5, 5.0]
    )
    np.testing.assert_allclose(cat.t_onset, [1.0, 2.5, 3.0])
    np.testing.assert_allclose(cat.duration, [0.2, 0.1, 0.1])
    np.testing.assert_allclose(cat.stress_drop, [1.5, 0.5, 1.0])
    np.testing.assert_allclose(cat.recurrence, [np.nan, 1.5, 0.5])
    assert meta_of(cat).units["stress_drop"] == "MPa"


# --------------------------------------------------------------------------- errors


def _tiny():
    return pd.DataFrame({"time": [0.0, 1.0, 2.0, 3.0], "shear_stress": [1.0, 2.0, 3.0, 4.0]})


@pytest.mark.parametrize(
    "table, match",
    [
        (pd.DataFrame({"time": [0.0, 1.0, 2.0]}), r"no 'shear_stress' column"),
        (pd.DataFrame({"shear_stress": [0.0, 1.0, 2.0]}), r"no 'time' column"),
        (pd.DataFrame({"time": [0.0, 1.0], "shear_stress": [1.0, 2.0]}), r"has 2 rows; .* at least 3"),
        (
            pd.DataFrame({"time": [0.0, 1.0, 1.0, 2.0], "shear_stress": [1.0] * 4}),
            r"row 2, column 'time': 1 s does not increase .* must increase strictly",
        ),
        (
            pd.DataFrame({"time": [0.0, 1.0, 2.0, 3.0], "shear_stress": [1.0, np.nan, 1.0, 1.0]}),
            r"row 1, column 'shear_stress': .* not a finite number",
        ),
        ([1, 2, 3], r"needs a pandas DataFrame"),
    ],
)
def test_bad_tables(table, match):
    with pytest.raises(DataError, match=match):
        events.detect(table)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"smooth": -1.0}, r"smooth = -1.0: must be a finite number > 0"),
        ({"min_drop": 0.0}, r"min_drop = 0.0: must be a finite number > 0"),
        ({"min_rate": float("nan")}, r"min_rate = nan: must be a finite number > 0"),
        ({"min_duration": -1.0}, r"min_duration = -1.0: must be a finite number >= 0"),
        ({"glitch_fraction": 0.0}, r"glitch_fraction = 0.0: must be a finite number > 0"),
        ({"slope_window": (0.8, 0.2)}, r"slope_window = \(0.8, 0.2\): need 0 <= start < end <= 1"),
    ],
)
def test_bad_parameters(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        events.detect(_tiny(), **kwargs)


def test_min_mu_drop_needs_mu():
    t = np.arange(0.0, 20.0, 1e-3)
    table, _ = stick_slip(t, [5.0, 15.0], [0.5, 0.5])
    with pytest.raises(DataError, match=r"min_mu_drop needs a 'mu' or 'normal_stress' column"):
        events.detect(table[["time", "shear_stress"]], min_mu_drop=0.01)


def test_catalogue_and_group_errors():
    with pytest.raises(DataError, match=r"unknown catalogue column\(s\) \['drop'\]"):
        events.make_catalogue([1.0], drop=[0.1])
    with pytest.raises(DataError, match=r"catalogue column 't_end' has 1 values for 2 events"):
        events.make_catalogue([1.0, 2.0], t_end=[1.1])
    cat = events.make_catalogue([1.0, 2.0])
    cat = events.catalogue.with_catalogue_meta(cat, source="rec.csv")
    with pytest.raises(DataError, match=r"rec.csv: no 'normal_stress' value to group by"):
        events.group_statistics([cat])


# --------------------------------------------------------------------------- CLI


def _cli(*argv):
    from stzlab.cli import main

    return main([str(a) for a in argv])


@pytest.fixture(scope="module")
def record_csv(tmp_path_factory, record_10khz):
    path = tmp_path_factory.mktemp("ev") / "record.csv"
    record_10khz[0].iloc[::10].to_csv(path, index=False)  # 1 kHz keeps the file small
    return path


def test_cli_json_and_out(record_csv, capsys):
    out = record_csv.with_name("catalog.csv")
    assert _cli("events", record_csv, "--json", "--out", out) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"summary", "settings", "events"}
    assert tuple(doc["summary"]) == events.SUMMARY_KEYS
    assert doc["summary"]["n_events"] == len(ONSETS)
    onsets = [e["t_onset"] for e in doc["events"]]
    np.testing.assert_allclose(onsets, ONSETS, atol=2e-3)
    written = pd.read_csv(out)
    assert list(written.columns) == list(events.CATALOG_COLUMNS)
    np.testing.assert_allclose(written.stress_drop, [e["stress_drop"] for e in doc["events"]], rtol=1e-8)


def test_cli_no_events_is_valid(tmp_path, capsys):
    path = tmp_path / "quiet.csv"
    t = np.arange(0.0, 10.0, 1e-3)
    pd.DataFrame({"time": t, "shear_stress": 1.0 + 0.1 * t}).to_csv(path, index=False)
    assert _cli("events", path, "--json") == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["summary"]["n_events"] == 0 and doc["events"] == []
    assert doc["summary"]["recurrence_mean"] is None


def test_cli_min_drop_option(record_csv, capsys):
    assert _cli("events", record_csv, "--json", "--min-drop", 0.5) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["summary"]["n_events"] == sum(d >= 0.5 for d in DROPS)


def test_cli_group_by(tmp_path, capsys):
    rng = np.random.default_rng(4)
    t = np.arange(0.0, 30.0, 1e-3)
    paths = []
    for sn, onsets in ((4.0, [5.0, 12.0, 19.0]), (8.0, [5.0, 20.0])):
        table, _ = stick_slip(t, onsets, [0.4] * len(onsets), rng)
        table["normal_stress"] = sn
        paths.append(tmp_path / f"p{sn:g}.csv")
        table.to_csv(paths[-1], index=False)
    assert _cli("events", "--group-by", "normal_stress", *paths, "--json") == 0
    rows = json.loads(capsys.readouterr().out)["groups"]
    assert [r["normal_stress"] for r in rows] == [4.0, 8.0]
    assert rows[0]["recurrence_mean"] == pytest.approx(7.0, abs=2e-3)
    assert rows[1]["recurrence_mean"] == pytest.approx(15.0, abs=2e-3)
    assert rows[1]["recurrence_std"] is None  # one interval: std undefined -> null


@pytest.mark.parametrize(
    "argv, match",
    [
        (["{rec}", "--out", "{rec}"], r"is the same file as the input FILE"),
        (["{rec}", "{rec}"], r"2 files given; give one FILE, or several with --group-by COLUMN"),
        (["{rec}", "--group-by", "temperature"], r"no column 'temperature' to group by"),
        (["{rec}", "--out", "{dir}/cat.txt"], r"cannot write a file with '.txt'"),
        (["{rec}", "--smooth", "0"], r"smooth = 0.0: must be a finite number > 0"),
    ],
)
def test_cli_errors_are_one_line_exit_2(record_csv, capsys, argv, match):
    args = [a.format(rec=record_csv, dir=record_csv.parent) for a in argv]
    assert _cli("events", *args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("stzlab events: error: ")
    assert __import__("re").search(match, err), err
