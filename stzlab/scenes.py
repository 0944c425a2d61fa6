"""The paper's scenes (Lieou et al. 2017, Figures 2-8): protocol + ingredients + outputs.

A scene runs the STZ model under the loading of one figure and returns tables, event
catalogues and *claims*: the paper's statement, the stated value, the value measured in
this run and a verdict. The notebooks in ``notebooks/`` are thin: a parameters cell, one
call into this module per result, one plot call, and the claim table. Every number in a
claim table is computed here from the run; nothing is typed into a notebook.

Lab units at this edge: normal stress [MPa], velocity [µm/s], time [s]; the model runs
in SI (``stzlab.units`` converts). Event catalogues come from ``stzlab.events.detect``
when that module is installed, otherwise from the solver's model-native events
(:attr:`stzlab.solve.Simulation.events`) converted to the same columns; the catalogue's
``attrs["source"]`` says which.

No matplotlib here (``stzlab.plot`` draws); no lmfit (``stzlab.fit`` fits, imported
lazily by the p655 scene only).
"""

import importlib
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from . import units
from .errors import ParameterError
from .loading import constant_rate, slide_hold_slide, velocity_steps
from .params import load_params, presets
from .solve import simulate

#: the paper's loading (Section 4): v = 5 µm/s, h = 500 µm, gdot = 1e-2 /s
VELOCITY = 5.0  # µm/s
CALIBRATED = "paper-calibrated"
FALLBACK = "table1-r0x10"
AS_PRINTED = "table1"

#: Values the paper states (Section 4), with the tolerance we use for a verdict
#: (docs/reproduce.md §Verdicts). "≈ 12 µm" is read as 12 µm ± 25 %.
STATED = {
    "recurrence": (10.0, 20.0),  # s, "recurrence time of 10-20 s" (Section 4, Fig 4 text)
    "thickness_drop": (9.0, 15.0),  # µm, "roughly 12 µm" (after eq (18)), ±25 %
    "thickness_drop_nominal": 12.0,  # µm
    "stick_slip_pressures": (4.0, 8.0),  # MPa, Fig 4 caption
    "steady_pressure": 2.0,  # MPa, "at p = 2 MPa and below ... steady sliding"
    "chi_rise_spread": 0.2,  # "roughly independent of p": (max - min)/mean of Δchi below this
    "stick_rate_fraction": 0.9,  # "almost always" gdot_pl >= imposed / 10
    "stick_rate_decades": (-1.5, -0.5),  # "roughly an order of magnitude smaller": log10 ratio
    "slip_rate_ratio": 10.0,  # "exceedingly large during slip": peak >= 10 x imposed
}

#: quick-mode (CI) and full settings per scene; a notebook parameter left at None takes these
SETTINGS = {
    "stick_slip": {
        False: {"pressures": [2.0, 4.0, 6.0, 8.0], "duration": 200.0, "dt": 0.01},
        True: {"pressures": [2.0, 4.0, 8.0], "duration": 100.0, "dt": 0.02},
    },
    "compactivity": {
        False: {"pressures": [4.0, 6.0, 8.0], "duration": 200.0, "dt": 0.01},
        True: {"pressures": [4.0, 8.0], "duration": 100.0, "dt": 0.02},
    },
    "recurrence": {
        False: {"pressures": [4.0, 5.0, 6.0, 7.0, 8.0], "duration": 200.0, "dt": 0.01},
        True: {"pressures": [4.0, 8.0], "duration": 100.0, "dt": 0.02},
    },
    "single": {
        False: {"pressures": [8.0], "duration": 200.0, "dt": 0.005},
        True: {"pressures": [8.0], "duration": 100.0, "dt": 0.01},
    },
    "velocity_step": {
        False: {"pressures": [8.0], "velocities": [5.0, 50.0, 5.0], "durations": [200.0, 60.0, 200.0], "dt": 0.02},
        True: {"pressures": [8.0], "velocities": [5.0, 50.0, 5.0], "durations": [100.0, 30.0, 100.0], "dt": 0.05},
    },
    "slide_hold_slide": {
        False: {"pressures": [8.0], "holds": [3.0, 10.0, 30.0, 100.0], "slide": 150.0, "dt": 0.02},
        True: {"pressures": [8.0], "holds": [3.0, 30.0], "slide": 120.0, "dt": 0.05},
    },
}


def settings(scene, quick=False, **given):
    """Scene settings: the ``given`` values that are not None, the rest from SETTINGS."""
    if scene not in SETTINGS:
        raise ParameterError(f"unknown scene {scene!r}; use one of {', '.join(SETTINGS)}")
    out = dict(SETTINGS[scene][bool(quick)])
    out.update({k: v for k, v in given.items() if v is not None})
    out["quick"] = bool(quick)
    return out


def default_preset():
    """The calibrated preset when it exists (calibration issue), else ``table1-r0x10``."""
    return CALIBRATED if CALIBRATED in presets() else FALLBACK


def resolve_preset(preset):
    """``preset`` itself, or :func:`default_preset` for None."""
    return default_preset() if preset is None else preset


def optional_module(name):
    """``stzlab.<name>`` if it is installed in this version, else None (parts of the
    package are built in parallel; scenes degrade to a clearly reported minimum)."""
    try:
        return importlib.import_module(f"stzlab.{name}")
    except ImportError:
        return None


# --- runs ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Run:
    """One simulation of a scene: preset, normal stress [MPa], the Simulation, its canonical
    table, event catalogue and summary (see :func:`catalogue`)."""

    preset: str
    normal_stress: float
    sim: object
    table: pd.DataFrame
    catalogue: pd.DataFrame
    summary: dict
    overrides: dict = field(default_factory=dict)

    @property
    def params(self):
        return self.sim.params

    @property
    def imposed_rate(self):
        """Imposed shear rate of the first segment, v/h [1/s]."""
        return self.sim.loading.segments[0].velocity / self.sim.params.h


def simulate_run(preset, loading, dt, overrides=None):
    """Run ``preset`` (+ overrides) under ``loading`` with uniform output every ``dt`` [s];
    a failed integration raises SolverError with the solver's reason."""
    params = load_params(preset, overrides or {})
    sim = simulate(params, loading, dt=dt).raise_for_status()
    table = sim.table()
    cat, summary = catalogue(sim, table)
    p = units.pa_to_mpa(loading.segments[0].normal_stress)
    return Run(preset, float(p), sim, table, cat, summary, dict(overrides or {}))


def stick_slip(preset, pressures, duration, velocity=VELOCITY, dt=0.01, overrides=None):
    """Constant-rate runs at each normal stress [MPa] for ``duration`` [s] at ``velocity``
    [µm/s] from the paper's initial state: {p: Run} (Figs 4-8)."""
    preset = resolve_preset(preset)
    v = units.um_per_s_to_m_per_s(velocity)
    return {float(p): simulate_run(preset, constant_rate(v, units.mpa_to_pa(p), float(duration)), dt, overrides)
            for p in pressures}


# --- event catalogues -----------------------------------------------------------------------
CATALOGUE_COLUMNS = ("t_onset", "t_end", "duration", "stress_drop", "mu_peak", "mu_drop", "thickness_drop",
                     "recurrence")


def catalogue(sim, table):
    """Event catalogue and summary of a simulation.

    With ``stzlab.events`` installed: ``events.detect(table)`` and ``events.summarize`` (the
    detector used for lab data). Otherwise the solver's model-native events, converted:
    stress_drop = (mu_onset - mu_end) p [MPa], thickness_drop = h1 (chi_onset - chi_end)
    [µm] (eq (18)), recurrence = time since the previous onset [s].
    """
    events = optional_module("events")
    if events is not None and hasattr(events, "detect"):
        cat = events.detect(table)
        summary = dict(events.summarize(cat))
        cat.attrs["source"] = "stzlab.events.detect"
        return cat, summary
    ev = sim.events
    p = units.pa_to_mpa(sim.loading.segments[0].normal_stress)
    h1 = sim.params.h1
    cat = pd.DataFrame({
        "t_onset": ev.t_onset, "t_end": ev.t_end, "duration": ev.duration,
        "stress_drop": (ev.mu_onset - ev.mu_end) * p,
        "mu_peak": ev.mu_onset, "mu_drop": ev.mu_onset - ev.mu_end,
        "thickness_drop": units.m_to_um(h1 * (ev.chi_onset - ev.chi_end)),
        "recurrence": np.concatenate([[math.nan], np.diff(ev.t_onset)]) if len(ev) else [],
    })
    cat.attrs["source"] = "Simulation.events (model-native)"
    summary = {
        "n_events": int(len(cat)),
        "recurrence_mean": _mean(cat.recurrence),
        "stress_drop_mean": _mean(cat.stress_drop),
        "thickness_drop_mean": _mean(cat.thickness_drop),
    }
    return cat, summary


def late(cat):
    """Events after the first (the first follows the initial loading from mu = 0.001)."""
    return cat.iloc[1:]


def late_stats(run):
    """Means over events after the first: n_late, recurrence [s], stress drop [MPa],
    thickness drop [µm], mu_peak, Δchi (= thickness drop / h1)."""
    lc = late(run.catalogue)
    h1_um = units.m_to_um(run.params.h1)
    return {
        "n_events": int(len(run.catalogue)),
        "n_late": int(len(lc)),
        "recurrence": _mean(lc.recurrence),
        "stress_drop": _mean(lc.stress_drop),
        "thickness_drop": _mean(lc.thickness_drop),
        "mu_peak": _mean(lc.mu_peak),
        "chi_drop": _mean(lc.thickness_drop) / h1_um,
    }


def stick_mask(table, cat):
    """True at output times inside a stick phase: after the end of an event and before the
    next onset (stick phases after the first event only)."""
    t = table.time.to_numpy()
    mask = np.zeros(t.size, dtype=bool)
    ends, onsets = cat.t_end.to_numpy(), cat.t_onset.to_numpy()
    for k in range(len(cat) - 1):
        mask |= (t > ends[k]) & (t < onsets[k + 1])
    return mask


def _mean(x):
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(x.mean()) if x.size else math.nan


# --- claims ---------------------------------------------------------------------------------
PASS, FAIL, UNTESTED = "pass", "fail", "not tested"


@dataclass(frozen=True)
class Claim:
    """One row of a claim table: figure number, preset (or data source), the paper's
    claim, the stated value, the measured value (text made from numbers of this run),
    verdict (pass / fail / not tested) and whether it counts toward the figure verdict."""

    figure: str
    source: str
    claim: str
    stated: str
    measured: str
    verdict: str
    counts: bool = True


def verdict(ok):
    """PASS / FAIL from a truth value; UNTESTED for None."""
    return UNTESTED if ok is None else (PASS if ok else FAIL)


def claims_frame(claims):
    """A DataFrame of Claim rows (the notebook's claim table)."""
    return pd.DataFrame([c.__dict__ for c in claims], columns=list(Claim.__dataclass_fields__))


def figure_verdict(claims):
    """PASS when every counted, tested claim passes; FAIL when one fails; UNTESTED when none
    was tested."""
    tested = [c for c in claims if c.counts and c.verdict != UNTESTED]
    if not tested:
        return UNTESTED
    return PASS if all(c.verdict == PASS for c in tested) else FAIL


def _fmt(x, nd=3):
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{nd}g}"


def _per_p(values, unit=""):
    return ", ".join(f"{p:g} MPa: {_fmt(v)}{unit}" for p, v in values.items())


def stick_slip_claims(figure, runs, counts=True):
    """Fig 4 claims for {p: Run} of one preset: stick-slip at 4-8 MPa, recurrence 10-20 s,
    steady sliding at 2 MPa, stick-phase loading slope below the initial one."""
    preset = next(iter(runs.values())).preset
    lo, hi = STATED["stick_slip_pressures"]
    out = []
    stats = {p: late_stats(r) for p, r in runs.items()}
    sel = {p: s for p, s in stats.items() if lo <= p <= hi}
    if sel:
        ok = all(s["n_late"] >= 2 for s in sel.values())
        out.append(Claim(figure, preset, "stick-slip at p = 4-8 MPa", "≥ 2 events after the first, each p",
                         "events after the first: " + _per_p({p: s["n_late"] for p, s in sel.items()}),
                         verdict(ok), counts))
        rl, rh = STATED["recurrence"]
        rec = {p: s["recurrence"] for p, s in sel.items()}
        ok = all(math.isfinite(v) and rl <= v <= rh for v in rec.values())
        out.append(Claim(figure, preset, "recurrence time 10-20 s", f"{rl:g}-{rh:g} s",
                         "mean recurrence: " + _per_p(rec, " s"), verdict(ok), counts))
    p2 = [p for p in runs if p <= STATED["steady_pressure"]]
    if p2:
        n = {p: stats[p]["n_late"] for p in p2}
        out.append(Claim(figure, preset, "p = 2 MPa and below: steady sliding", "0 events after the first",
                         "events after the first: " + _per_p(n), verdict(all(v == 0 for v in n.values())), counts))
    slopes = {p: loading_slopes(r) for p, r in runs.items() if len(r.catalogue) >= 2}
    if slopes:
        ratio = {p: s[1] / s[0] for p, s in slopes.items()}
        out.append(Claim(figure, preset, "stick-phase slope of s(t) below the initial loading slope (aseismic slip)",
                         "ratio < 1", "stick / initial slope: " + _per_p(ratio),
                         verdict(all(v < 1 for v in ratio.values())), counts))
    return out


def loading_slopes(run):
    """(initial, stick) loading slopes of the shear stress [MPa/s]: the initial one over the
    first 20 % of the time to the first onset, the stick one the median over the stick
    phases after the first event of a line fitted to their central half."""
    t = run.table.time.to_numpy()
    s = run.table.shear_stress.to_numpy()
    cat = run.catalogue
    t1 = float(cat.t_onset.iloc[0])
    sel = t <= 0.2 * t1
    initial = np.polyfit(t[sel], s[sel], 1)[0]
    stick = []
    for k in range(len(cat) - 1):
        a, b = float(cat.t_end.iloc[k]), float(cat.t_onset.iloc[k + 1])
        m = (t > a + 0.25 * (b - a)) & (t < a + 0.75 * (b - a))
        if m.sum() >= 3:
            stick.append(np.polyfit(t[m], s[m], 1)[0])
    return float(initial), float(np.median(stick)) if stick else math.nan


def compactivity_claims(figure, runs, counts=True):
    """Fig 6 claims: chi rises during stick and drops at slip; the rise is roughly
    independent of p (p >= 4 MPa); thickness drop ≈ 12 µm."""
    preset = next(iter(runs.values())).preset
    lo, _ = STATED["stick_slip_pressures"]
    runs = {p: r for p, r in runs.items() if p >= lo and len(r.catalogue) >= 2}
    if not runs:
        return [Claim(figure, preset, "chi rises during stick, drops at slip", "stick-slip at p ≥ 4 MPa",
                      "no stick-slip at p ≥ 4 MPa", FAIL, counts)]
    rising, drops = {}, {}
    for p, r in runs.items():
        m = stick_mask(r.table, r.catalogue)
        dchi = np.gradient(r.table.chi.to_numpy(), r.table.time.to_numpy())
        rising[p] = float(np.mean(dchi[m] > 0)) if m.any() else math.nan
        drops[p] = late_stats(r)["chi_drop"]
    out = [Claim(figure, preset, "chi increases during the stick phase", "fraction of stick time with dchi/dt > 0 ≥ 0.9",
                 _per_p(rising), verdict(all(v >= 0.9 for v in rising.values())), counts),
           Claim(figure, preset, "chi drops abruptly at slip", "Δchi > 0 at every event",
                 "mean Δchi: " + _per_p(drops), verdict(all(v > 0 for v in drops.values())), counts)]
    vals = np.array(list(drops.values()))
    if len(vals) >= 2:
        spread = float((vals.max() - vals.min()) / vals.mean())
        out.append(Claim(figure, preset, "extent of the chi increase roughly independent of p",
                         f"(max-min)/mean of Δchi < {STATED['chi_rise_spread']:g}", f"{spread:.3g}",
                         verdict(spread < STATED["chi_rise_spread"]), counts))
    th = {p: late_stats(r)["thickness_drop"] for p, r in runs.items()}
    out.append(thickness_claim(figure, preset, th, counts))
    return out


def thickness_claim(figure, source, drops, counts=True):
    """Thickness drop per event ≈ 12 µm (stated after eq (18)); ``drops`` {p: µm}."""
    lo, hi = STATED["thickness_drop"]
    ok = all(math.isfinite(v) and lo <= v <= hi for v in drops.values())
    return Claim(figure, source, "thickness drop per event ≈ 12 µm", f"{lo:g}-{hi:g} µm (12 µm ± 25 %)",
                 "mean drop: " + _per_p(drops, " µm"), verdict(ok), counts)


def recurrence_claim(figure, source, rec, counts=True):
    """Recurrence 10-20 s at every p of ``rec`` {p: s}."""
    rl, rh = STATED["recurrence"]
    ok = all(math.isfinite(v) and rl <= v <= rh for v in rec.values())
    return Claim(figure, source, "recurrence 10-20 s (experiments)", f"{rl:g}-{rh:g} s (stated, not data)",
                 "model mean recurrence: " + _per_p(rec, " s"), verdict(ok), counts)


def plastic_rate_stats(run):
    """Plastic rate in the stick phases relative to the imposed rate: median log10 ratio,
    fraction of stick time with ratio >= 0.1, minimum ratio, and the peak ratio in slip."""
    m = stick_mask(run.table, run.catalogue)
    ratio = run.table.gdot_pl.to_numpy() / run.imposed_rate
    if not m.any():
        return {"median_decades": math.nan, "fraction_above_tenth": math.nan, "min_ratio": math.nan,
                "peak_ratio": float(ratio.max())}
    return {"median_decades": float(np.median(np.log10(ratio[m]))),
            "fraction_above_tenth": float(np.mean(ratio[m] >= 0.1)),
            "min_ratio": float(ratio[m].min()),
            "peak_ratio": float(ratio.max())}


def plastic_rate_claims(figure, run, counts=True):
    """Fig 7 claims for one Run (p = 8 MPa)."""
    s = plastic_rate_stats(run)
    if not math.isfinite(s["median_decades"]):
        return [Claim(figure, f"{run.preset}, {run.normal_stress:g} MPa", "gdot_pl in the stick phase vs imposed rate",
                      "stick-slip", f"no stick phase: {len(run.catalogue)} slip events, peak gdot_pl/gdot = "
                      f"{_fmt(s['peak_ratio'])}", FAIL, counts)]
    lo, hi = STATED["stick_rate_decades"]
    f = STATED["stick_rate_fraction"]
    src = f"{run.preset}, {run.normal_stress:g} MPa"
    return [
        Claim(figure, src, "stick phase: gdot_pl roughly an order of magnitude below the imposed rate "
              "(caption; the text says within a decade: information only)",
              f"median log10(gdot_pl/gdot) in [{lo:g}, {hi:g}]", f"{_fmt(s['median_decades'])}",
              verdict(math.isfinite(s["median_decades"]) and lo <= s["median_decades"] <= hi), False),
        Claim(figure, src, "stick phase: gdot_pl almost always within an order of magnitude of the imposed rate",
              f"fraction of stick time with gdot_pl ≥ gdot/10 ≥ {f:g}", _fmt(s["fraction_above_tenth"]),
              verdict(math.isfinite(s["fraction_above_tenth"]) and s["fraction_above_tenth"] >= f), counts),
        Claim(figure, src, "gdot_pl never drops to 0 during stick", "min gdot_pl/gdot > 0",
              _fmt(s["min_ratio"]), verdict(math.isfinite(s["min_ratio"]) and s["min_ratio"] > 0), counts),
        Claim(figure, src, "gdot_pl exceedingly large during slip", f"peak gdot_pl/gdot ≥ {STATED['slip_rate_ratio']:g}",
              _fmt(s["peak_ratio"]), verdict(s["peak_ratio"] >= STATED["slip_rate_ratio"]), counts),
    ]


# --- Figures 2 and 3: rate-and-state-like transients -----------------------------------------
def velocity_step(preset, normal_stress, velocities, durations, dt=0.02, overrides=None):
    """Velocity-step run (Fig 2): load-point velocities [µm/s] held for durations [s] at
    normal stress [MPa]."""
    v = [units.um_per_s_to_m_per_s(x) for x in velocities]
    return simulate_run(resolve_preset(preset), velocity_steps(v, list(durations), units.mpa_to_pa(normal_stress)),
                        dt, overrides)


def shear_strain(run):
    """Accumulated shear strain gdot t = load-point displacement / h [-] (Figs 2-3 x axis)."""
    return units.um_to_m(run.table.lp_disp.to_numpy()) / run.params.h


def rsf_mapping(run, velocity):
    """STZ -> RSF A, A-B, B [-, divided by p] and L [-, strain] at the run's pressure and
    ``velocity`` [µm/s] from ``stzlab.model.mapping`` (eqs 11-13); None if not installed."""
    mapping = optional_module("model.mapping")
    if mapping is None:
        return None
    m = mapping.stz_to_rsf(run.params, units.mpa_to_pa(run.normal_stress), units.um_per_s_to_m_per_s(velocity))
    p = units.mpa_to_pa(run.normal_stress)
    return {"A": m.A / p, "A_minus_B": m.A_minus_B / p, "B": (m.A - m.A_minus_B) / p, "L": m.L,
            "mu_ss": m.mu_ss, "chi_ss": m.chi_ss}


def steady_friction(run, velocity):
    """Steady-state friction mu_ss at the run's pressure and ``velocity`` [µm/s] (the
    largest-chi root of model.steady.steady_states), NaN if none."""
    from .model import steady, stz

    th = stz.pack(run.params, units.mpa_to_pa(run.normal_stress), units.um_per_s_to_m_per_s(velocity))
    roots = steady.steady_states(th)
    return max(roots, key=lambda r: r[1])[0] if roots else math.nan


def velocity_step_measures(run, velocities, durations):
    """Per step k >= 1: its time [s], friction just before, the extreme just after (direct
    effect) and at the end of the step (evolution), and the algebraic steady states at both
    velocities."""
    t = run.table.time.to_numpy()
    mu = run.table.mu.to_numpy()
    bounds = np.concatenate([[0.0], np.cumsum(durations)])
    rows = []
    for k in range(1, len(velocities)):
        before = mu[t <= bounds[k]][-1]
        seg = (t > bounds[k]) & (t <= bounds[k + 1])
        up = velocities[k] > velocities[k - 1]
        extreme = mu[seg].max() if up else mu[seg].min()
        rows.append({"step": k, "t_step": bounds[k], "v_before": velocities[k - 1], "v_after": velocities[k],
                     "mu_before": before,
                     "mu_direct": extreme, "mu_end": mu[seg][-1],
                     "mu_ss_before": steady_friction(run, velocities[k - 1]),
                     "mu_ss_after": steady_friction(run, velocities[k])})
    return pd.DataFrame(rows)


def _no_stick_slip(figure, src, run, tol=1e-3):
    """No model-native slip event (rate crossing with a peak >= 2x the imposed rate and a
    friction drop) away from the loading's segment boundaries: at a velocity change the
    imposed rate jumps through gdot_pl, and the solver pairs those boundary crossings into
    a segment-long "event" (docs/reproduce.md), which is not a stick-slip event."""
    ev = run.sim.events
    b = run.sim.loading.boundaries
    near = lambda t: np.min(np.abs(b - t)) < tol  # noqa: E731
    real = [k for k, (a, e) in enumerate(zip(ev.t_onset, ev.t_end)) if not (near(a) or near(e))]
    return Claim(figure, src, "outside the stick-slip regime",
                 "0 model-native slip events (away from velocity changes)",
                 f"{len(real)} events ({len(ev) - len(real)} boundary artefacts ignored)", verdict(not real))


def velocity_step_claims(figure, run, steps, mapping=None):
    """Fig 2 claims: no stick-slip; direct effect (friction moves with the velocity at the
    step) then a gradual approach to the new steady state."""
    src = f"{run.preset}, {run.normal_stress:g} MPa"
    out = [_no_stick_slip(figure, src, run)]
    for _, s in steps.iterrows():
        sign = 1.0 if s.v_after > s.v_before else -1.0
        direct = sign * (s.mu_direct - s.mu_before)
        out.append(Claim(figure, src, f"direct effect at step {s.v_before:g}→{s.v_after:g} µm/s",
                         "friction first moves with the velocity (Δmu·sign > 0)", f"{direct:.3g}",
                         verdict(direct > 0)))
        err = abs(s.mu_end - s.mu_ss_after)
        out.append(Claim(figure, src, f"gradual approach to the new steady state ({s.v_after:g} µm/s)",
                         "|mu(end) - mu_ss| < 1e-3", f"{err:.2g} (mu_ss = {s.mu_ss_after:.5f})",
                         verdict(err < 1e-3)))
    if mapping is not None:
        out.append(Claim(figure, src, "A, B, L from the STZ→RSF mapping (eqs 11-13)", "annotated",
                         f"A/p = {mapping['A']:.3g}, B/p = {mapping['B']:.3g}, L = {mapping['L']:.3g} (strain)",
                         UNTESTED, False))
    else:
        out.append(Claim(figure, src, "A, B, L from the STZ→RSF mapping (eqs 11-13)", "annotated",
                         "stzlab.model.mapping not installed in this version", UNTESTED, False))
    return out


def slide_hold(preset, normal_stress, holds, slide, velocity=VELOCITY, dt=0.02, overrides=None):
    """Slide-hold-slide run (Fig 3): slide [s] at ``velocity`` [µm/s], then each hold [s]
    followed by a slide, at normal stress [MPa]."""
    v = units.um_per_s_to_m_per_s(velocity)
    return simulate_run(resolve_preset(preset), slide_hold_slide(v, float(slide), list(holds),
                                                                 units.mpa_to_pa(normal_stress)), dt, overrides)


def healing(run, holds, slide):
    """Per hold: start time [s] and shear strain of the hold, friction before it, the peak
    on re-sliding and Δmu = peak - before (frictional healing)."""
    t = run.table.time.to_numpy()
    mu = run.table.mu.to_numpy()
    rows, start = [], slide
    for hold in holds:
        before = mu[t <= start][-1]
        reslide = (t > start + hold) & (t <= start + hold + slide)
        peak = mu[reslide].max()
        strain = units.um_to_m(run.table.lp_disp.to_numpy()[t <= start][-1]) / run.params.h
        rows.append({"hold": hold, "t_hold": start, "strain_at_hold": strain, "mu_before": before, "mu_peak": peak,
                     "healing": peak - before})
        start += hold + slide
    return pd.DataFrame(rows)


#: smallest healing Δmu we call a peak: about the friction noise of a biaxial record (1e-4,
#: cf. reports/p655_rsf_fits.md noise 2-4e-4)
HEALING_RESOLUTION = 1e-4


def slide_hold_claims(figure, run, heal):
    """Fig 3 claims: no stick-slip; a peak on re-sliding after each hold (healing) that
    grows with the hold time (typical of sheared granular layers)."""
    src = f"{run.preset}, {run.normal_stress:g} MPa"
    h = heal.healing.to_numpy()
    return [
        _no_stick_slip(figure, src, run),
        Claim(figure, src, "peak friction on re-sliding after a hold",
              f"Δmu > {HEALING_RESOLUTION:g} (lab friction resolution) after every hold",
              ", ".join(f"{a:g} s: {b:.3g}" for a, b in zip(heal.hold, h)),
              verdict(bool(np.all(h > HEALING_RESOLUTION)))),
        Claim(figure, src, "healing grows with hold time", "Δmu increasing in hold time",
              "differences: " + ", ".join(f"{d:.3g}" for d in np.diff(h)), verdict(bool(np.all(np.diff(h) > 0)))),
    ]


# --- Figures 5 and 8: experiments -----------------------------------------------------------
def read_experiment(path, recipe=None):
    """An experiment record as a tidy table (``stzlab.io.read``, then ``stzlab.reduce`` with
    ``recipe`` if given). Raises DataError-family errors from the readers."""
    io = optional_module("io")
    if io is None or not hasattr(io, "read"):
        raise ParameterError("reading experiment files needs stzlab.io.read, not installed in this version")
    table = io.read(path)
    if recipe is not None:
        reduce = optional_module("reduce")
        if reduce is None:
            raise ParameterError("a reduction recipe needs stzlab.reduce, not installed in this version")
        table = reduce.apply(table, reduce.load_recipe(recipe))
    return table


def experiment_catalogue(table):
    """Catalogue and summary of an experiment table with the lab detector."""
    events = optional_module("events")
    if events is None:
        raise ParameterError("detecting events in experiments needs stzlab.events, not installed in this version")
    cat = events.detect(table)
    return cat, dict(events.summarize(cat))


def align_time(model_cat, exp_cat, k_model=1, k_exp=1):
    """Time shift [s] to add to the experiment so that its event ``k_exp`` starts with the
    model's event ``k_model`` (the paper shifts the data horizontally, Fig 5 caption)."""
    if len(model_cat) <= k_model or len(exp_cat) <= k_exp:
        k_model, k_exp = 0, 0
    if not len(model_cat) or not len(exp_cat):
        return 0.0
    return float(model_cat.t_onset.iloc[k_model] - exp_cat.t_onset.iloc[k_exp])


def experiment_claims(figure, run, exp_cat, label):
    """Model vs one experiment: mean recurrence and stress drop within 25 %."""
    ms, es = late_stats(run), {"recurrence": _mean(late(exp_cat).recurrence),
                               "stress_drop": _mean(late(exp_cat).stress_drop)}
    out = []
    for key, unit in (("recurrence", "s"), ("stress_drop", "MPa")):
        rel = abs(ms[key] - es[key]) / es[key] if es[key] else math.nan
        out.append(Claim(figure, f"{run.preset} vs {label}", f"model {key.replace('_', ' ')} agrees with experiment",
                         "within 25 %", f"model {_fmt(ms[key])} {unit}, experiment {_fmt(es[key])} {unit}",
                         verdict(math.isfinite(rel) and rel <= 0.25)))
    return out


def recurrence_slope_claim(figure, source, points, counts=True):
    """Recurrence decreases with normal stress (Section 1 experiments, Fig 8): least-squares
    slope of the mean recurrence vs p [s/MPa] < 0 (data/paper_claims.toml has the same target)."""
    pts = points[np.isfinite(points["mean"])]
    if len(pts) < 2:
        return Claim(figure, source, "recurrence decreases with normal stress", "slope < 0 s/MPa",
                     f"{len(pts)} pressure(s) with a recurrence", FAIL, counts)
    slope = float(np.polyfit(pts.normal_stress, pts["mean"], 1)[0])
    return Claim(figure, source, "recurrence decreases with normal stress", "slope < 0 s/MPa",
                 f"{slope:.3g} s/MPa", verdict(slope < 0), counts)


def calibration_claims(figure, preset, targets=None):
    """The calibration targets (``data/paper_claims.toml``) evaluated by ``stzlab.calibrate``
    for ``preset``, one information row per target (the calibration's own reading of the
    paper, next to this report's); [] if stzlab.calibrate is not installed."""
    calibrate = optional_module("calibrate")
    if calibrate is None:
        return []
    claims = calibrate.load_targets(targets or repository_path("data", "paper_claims.toml"))
    res = calibrate.evaluate(load_params(preset), claims)
    out = []
    for tg in claims.targets:
        if tg.quantity == "recurrence_slope":
            measured = f"{_fmt(res['recurrence_slope'])} s/MPa"
        else:
            measured = ", ".join(f"{p:g} MPa: {_fmt(res['per_run'][str(p)][tg.quantity])}" for p in tg.runs)
        bounds = f"[{_fmt(tg.lo)}, {_fmt(tg.hi)}] {calibrate.QUANTITIES[tg.quantity]}".strip()
        out.append(Claim(figure, f"{preset} (calibration target)", tg.name, f"{tg.quantity} in {bounds}", measured,
                         verdict(res["misfits"][tg.name] == 0), False))
    return out


def recurrence_points(runs):
    """Per run: normal stress [MPa], every recurrence interval after the first event [s] and
    their mean (Fig 8's open and filled squares)."""
    rows = []
    for p, r in runs.items():
        rec = late(r.catalogue).recurrence.to_numpy(dtype=float)
        rec = rec[np.isfinite(rec)]
        rows.append({"normal_stress": p, "intervals": rec, "mean": float(rec.mean()) if rec.size else math.nan})
    return pd.DataFrame(rows)


def as_paths(value):
    """A list of paths from None, one path or a list of paths (notebook parameters)."""
    if value is None:
        return []
    return [value] if isinstance(value, (str, bytes)) or hasattr(value, "__fspath__") else list(value)


def experiment_recurrence(table, cat):
    """Per experimental event after the first: normal stress at its onset [MPa] (rounded to
    0.1 MPa; needs a ``normal_stress`` column) and its recurrence [s] (Fig 8 circles)."""
    if "normal_stress" not in table:
        raise ParameterError("the experiment table has no normal_stress column (needed for Fig 8)")
    lc = late(cat)
    p = np.interp(lc.t_onset, table.time, table.normal_stress)
    return pd.DataFrame({"normal_stress": np.round(p, 1), "recurrence": lc.recurrence.to_numpy(dtype=float)})


# --- real data: p655 ------------------------------------------------------------------------
def repository_path(*parts):
    """A path inside the source repository: next to the package (a clone or an editable
    install), else under the current directory (a regular install run from the clone)."""
    import pathlib

    here = pathlib.Path(__file__).resolve().parent.parent.joinpath(*parts)
    return here if here.exists() else pathlib.Path.cwd().joinpath(*parts)


P655_PAIRS = ((2.2, 22.0), (23.0, 232.0))  # nominal velocity steps of p655 [µm/s] (benchmarks/p655_rsf_fits.py)
P655_STIFFNESS = 1.6e-3  # apparatus stiffness [1/µm] (benchmarks/p655_rsf_fits.py, k fixed)


def steady_start(params, normal_stress, velocity):
    """``params`` with the initial state at the steady state for normal stress [Pa] and
    load-point velocity [m/s] (largest-chi root), or unchanged when there is none."""
    from .model import steady, stz

    roots = steady.steady_states(stz.pack(params, normal_stress, velocity))
    if not roots:
        return params
    mu, chi = max(roots, key=lambda r: r[1])
    return params.replace(mu_init=mu, chi_init=chi)


def p655_fit_table(data=None, recipe=None, quick=False):
    """Every p655 velocity step fitted with the aging and slip laws, k fixed at
    P655_STIFFNESS and fitted: one row per fit (a, b, Dc [µm], k [1/µm] with standard errors,
    rms residual over the pre-step noise). None in quick mode (it takes ~30 s)."""
    if quick:
        return None
    io, reduce, fit = optional_module("io"), optional_module("reduce"), optional_module("fit")
    if None in (io, reduce, fit):
        return None
    data = data or repository_path("data", "p655", "p655intact100l")
    recipe = recipe or repository_path("data", "p655", "p655_recipe.toml")
    table = reduce.apply(io.read(data), reduce.load_recipe(recipe))
    rows = []
    for info, res in fit.fit_step_catalogue(table, P655_PAIRS, laws=("aging", "slip"),
                                            stiffnesses=(P655_STIFFNESS, None)):
        p = res.to_json()["params"]
        v1, v2 = info["velocities"][:2]
        rows.append({"normal_stress [MPa]": round(info.get("normal_stress", math.nan), 1),
                     "step [µm/s]": f"{v1:.3g}→{v2:.3g}", "law": info["law"],
                     "k mode": "fitted" if info["k"] == "fitted" else "fixed",
                     **{f"{n}": p[n]["value"] for n in ("a", "b", "Dc", "k")},
                     **{f"{n} stderr": p[n]["stderr"] for n in ("a", "b", "Dc", "k")},
                     "rms/noise": math.sqrt(res.chisqr / res.ndata) / info["noise"], "success": res.success})
    return pd.DataFrame(rows)


def p655_report(preset=None, data=None, recipe=None, quick=False, max_windows=None, law="aging"):
    """p655: read + reduce, RSF fits of its velocity steps, STZ under the same loading.

    The record is reduced with its recipe, every velocity step 2.2 -> 22 and 23 -> 232 µm/s
    is fitted with the ``law`` (k fixed at P655_STIFFNESS; quick: the first step only), and
    for each step the STZ model (``preset``) runs through the window's load-point history
    at its normal stress, starting from its steady state at the first velocity. Returns
    {"log": [lines], "claims": [Claim], "values": {...}, "fits": DataFrame or None,
    "windows": [dict(info, rsf=curve DataFrame, stz=Run)]}; parts whose modules are not
    installed are logged and reported as not tested (never faked).
    """
    log, claims, values = [], [], {}
    missing = [m for m in ("io", "reduce", "fit") if optional_module(m) is None]
    if missing:
        log.append("not installed in this version: " + ", ".join(f"stzlab.{m}" for m in missing))
        claims.append(Claim("p655", "p655", "RSF fit of the velocity steps and STZ under the same loading",
                            "report built", "needs " + ", ".join(f"stzlab.{m}" for m in missing), UNTESTED, False))
        return {"log": log, "claims": claims, "values": values, "fits": None, "windows": []}
    io, reduce, fit = optional_module("io"), optional_module("reduce"), optional_module("fit")
    data = data or repository_path("data", "p655", "p655intact100l")
    recipe = recipe or repository_path("data", "p655", "p655_recipe.toml")
    table = reduce.apply(io.read(data), reduce.load_recipe(recipe))
    log.append(f"{data}: {len(table)} rows, reduced with {recipe}")
    pairs = P655_PAIRS[:1] if quick else P655_PAIRS
    fits = fit.fit_step_catalogue(table, pairs, laws=(law,), stiffnesses=(P655_STIFFNESS,))
    n = max_windows if max_windows is not None else (1 if quick else len(fits))
    fits = fits[:n]
    preset = resolve_preset(preset)
    rows, windows = [], []
    for info, res in fits:
        w = res.windows[0]
        p_pa = units.mpa_to_pa(info["normal_stress"])
        v = [units.um_per_s_to_m_per_s(x) for x in w.velocities]
        params = steady_start(load_params(preset), p_pa, v[0])
        sim = simulate(params, w.loading(p_pa), dt=max(0.05, float(np.median(np.diff(w.t)))))
        tab = sim.table()
        tab["time"] = tab["time"] + w.t[0]
        cat, summary = catalogue(sim, tab) if sim.ok else (pd.DataFrame(), {})
        stz_run = Run(preset, info["normal_stress"], sim, tab, cat, summary)
        mapping = optional_module("model.mapping")
        stz_amb = math.nan
        if mapping is not None:
            try:
                m = mapping.stz_to_rsf(params, p_pa, v[1])
                stz_amb = m.A_minus_B / p_pa
            except ValueError as exc:
                log.append(f"STZ->RSF mapping at {info['normal_stress']:.1f} MPa: {exc}")
        label = f"{info['normal_stress']:.0f} MPa, {w.velocities[0]:.3g}→{w.velocities[1]:.3g} µm/s"
        rows.append({"window": label, "t_step": info["t_step"], "law": law, "a": res.values["a"],
                     "b": res.values["b"], "a_minus_b": res.values["a"] - res.values["b"], "Dc_um": res.values["Dc"],
                     "success": res.success, "stz_ok": sim.ok, "stz_events": len(cat),
                     "stz_A_minus_B_over_p": stz_amb})
        windows.append({"label": label, "rsf": res.curves()[0], "stz": stz_run, "info": info})
        log.append(f"{label}: RSF a-b = {rows[-1]['a_minus_b']:.3g}; STZ ({preset}) {'ok' if sim.ok else sim.message}, "
                   f"{len(cat)} slip events, (A-B)/p = {stz_amb:.3g}")
    fits_df = pd.DataFrame(rows)
    if not len(fits_df):
        claims.append(Claim("p655", "p655", "velocity steps found and fitted", "≥ 1 step", "0 steps", FAIL))
        return {"log": log, "claims": claims, "values": values, "fits": fits_df, "windows": windows}
    claims.append(Claim("p655", f"p655, {law} law", "RSF fits of the velocity steps converge", "every fit succeeds",
                        f"{int(fits_df.success.sum())}/{len(fits_df)}", verdict(bool(fits_df.success.all()))))
    claims.append(Claim("p655", f"p655, {law} law", "fitted a, b, Dc in the usual lab ranges",
                        "a, b in 0.003-0.01, Dc in 1-100 µm",
                        "; ".join(f"{r.window}: a {r.a:.3g}, b {r.b:.3g}, Dc {r.Dc_um:.3g} µm" for r in fits_df.itertuples()),
                        verdict(bool(((fits_df.a.between(0.003, 0.01)) & fits_df.b.between(0.003, 0.01)
                                      & fits_df.Dc_um.between(1, 100)).all()))))
    same = [(math.copysign(1, r.a_minus_b) == math.copysign(1, r.stz_A_minus_B_over_p))
            for r in fits_df.itertuples() if math.isfinite(r.stz_A_minus_B_over_p)]
    claims.append(Claim("p655", f"STZ ({preset}) vs data", "STZ steady-state rate dependence has the data's sign",
                        "sign of (A-B)/p (eqs 12) = sign of fitted a-b",
                        "; ".join(f"{r.window}: data {r.a_minus_b:+.3g}, STZ {r.stz_A_minus_B_over_p:+.3g}"
                                  for r in fits_df.itertuples()), verdict(all(same) if same else None)))
    values = {"a_minus_b_first": float(fits_df.a_minus_b.iloc[0]), "n_fits": float(len(fits_df))}
    return {"log": log, "claims": claims, "values": values, "fits": fits_df, "windows": windows}
