"""Calibration of the STZ waveform chi-square at the true set, against the number of cycles.

A record we did not write (benchmarks/independent_stz.py: the paper's equations, scipy BDF at
rtol 1e-10, 10 Hz) of the glass-beads-8mpa set at 8 MPa and 5.81 µm/s is integrated once,
noise-free, for the longest duration; each shorter record is its first D seconds, with its own
Gaussian load-cell noise (2e-3 MPa) per seed. No fit: the objective (``fitting.stz_objective``,
the waveform residuals and the five catalogue statistics) is evaluated at the true set, and
chi-square / dof (dof = residuals - 4, the default varied set) and the rate of p < P_REJECT
(``fitting.stz_checks``) are tabulated against the stacked cycle count n. "before" is the
covariance of the mean cycle without ``stz_waveform.phase_covariance`` and with the former noise
floor (a quarter of the noise variance); "after" is the objective as it is.

Usage: python benchmarks/waveform_calibration.py [--seeds N]   (about 1 CPU s per record)
writes reports/waveform_calibration.md and .json.
"""

import argparse
import json
import math
import pathlib
import sys
import time

import numpy as np
from scipy.stats import chi2

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import independent_stz  # noqa: E402

from stzlab.fitting import stz_checks, stz_objective, stz_waveform  # noqa: E402
from stzlab.fitting.stz_record import record_of, without_thickness  # noqa: E402
from stzlab.model.presets import load_params  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
PRESET, VELOCITY, P_MPA, NOISE_MPA = "glass-beads-8mpa", 5.81, 8.0, 2e-3
#: record durations [s]: about 6, 8, 10, 12, 15, 20 and 30 stacked cycles (recurrence 9.7 s)
DURATIONS = (80.0, 100.0, 120.0, 140.0, 170.0, 220.0, 330.0)
#: steady-state records: windows from STEADY_START s of one long run (no ring-down from the
#: initial state, as in a lab record's late part), about 3, 4, 6, 8, 10 and 15 cycles
STEADY_START = 300.0
STEADY_DURATIONS = (50.0, 60.0, 80.0, 100.0, 120.0, 170.0)
N_VARIED = 4


def before_chol(target, sigma, dt):
    """The Cholesky factor of the mean cycle's covariance as it was: no phase term, bulk floor 1/4."""
    floor, stz_waveform.NOISE_FLOOR = stz_waveform.NOISE_FLOOR, 0.25
    try:
        cov = stz_waveform.cycle_covariance(target.stack.cycles, sigma) / target.stack.n
    finally:
        stz_waveform.NOISE_FLOOR = floor
    return np.linalg.cholesky(cov)


def window(clean, start, duration):
    """The clean table from ``start`` [s] for ``duration`` [s], its time and load point from 0."""
    tb = clean[(clean["time"] >= start - 1e-9) & (clean["time"] <= start + duration + 1e-9)].copy()
    tb["time"] -= start
    tb["lp_disp"] -= tb["lp_disp"].iloc[0]
    return tb.reset_index(drop=True)


def score(truth, clean, duration, seed, start=0.0):
    """{n, m, chi2/dof before and after, p after} of the true set on one noisy record: the
    clean table's ``duration`` s from ``start`` s with its own noise."""
    tb = window(clean, start, duration)
    tb["shear_stress"] = tb["shear_stress"] + np.random.default_rng(1000 + seed).normal(0.0, NOISE_MPA, len(tb))
    tb["mu"] = tb["shear_stress"] / tb["normal_stress"]
    rec = without_thickness(record_of(tb, waveform=True))
    run = stz_objective.evaluate_model(truth, rec)
    r_stats = stz_objective.residual_of(run.stats, rec)
    out = {"duration": duration, "seed": seed, "n": rec.target.stack.n, "m": len(rec.target.stack.tau)}
    old = rec.target._replace(chol=before_chol(rec.target, rec.sigma, rec.dt))
    for name, target in (("before", old), ("after", rec.target)):
        r = np.concatenate([stz_waveform.residuals(run.stack, target), r_stats])
        dof = len(r) - N_VARIED
        x = float(r @ r)
        out[name] = {"chi2_dof": x / dof, "p": float(chi2.sf(x, dof)), "dof": dof}
    rw = r[: out["m"]]
    out["after"]["waveform_chi2_m"] = float(rw @ rw) / out["m"]
    out["after"]["stats_z"] = dict(zip(rec.stats, map(float, r_stats)))
    return out


def parts_rows(rows):
    """Markdown rows of the "after" objective split: waveform chi-square per grid point, and the
    median z of each catalogue statistic (model - record over its standard error)."""
    keys = list(rows[0]["after"]["stats_z"])
    lines = [
        "| cycles n | waveform χ²/m (median, range) | " + " | ".join(f"z {k}" for k in keys) + " |",
        "|---|---|" + "---|" * len(keys),
    ]
    for d in DURATIONS:
        sel = [r["after"] for r in rows if r["duration"] == d]
        w = [a["waveform_chi2_m"] for a in sel]
        z = [f"{np.median([a['stats_z'][k] for a in sel]):+.1f}" for k in keys]
        n = "/".join(str(x) for x in sorted({r["n"] for r in rows if r["duration"] == d}))
        lines.append(f"| {n} | {np.median(w):.2f} ({min(w):.2f}–{max(w):.2f}) | " + " | ".join(z) + " |")
    return lines


def table_rows(rows, durations=DURATIONS):
    """Markdown rows: per duration, n cycles, and before/after median, range and rejection rate."""
    lines = []
    for d in durations:
        sel = [r for r in rows if r["duration"] == d]
        ns = sorted({r["n"] for r in sel})
        cells = [f"{d:g}", "/".join(map(str, ns)), str(len(sel))]
        for name in ("before", "after"):
            x = [r[name]["chi2_dof"] for r in sel]
            rej = sum(r[name]["p"] < stz_checks.P_REJECT for r in sel)
            cells += [f"{np.median(x):.2f}", f"{min(x):.2f}–{max(x):.3g}", f"{rej}/{len(sel)}"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    truth = load_params(PRESET)
    t0, c0 = time.perf_counter(), time.process_time()
    long = max(max(DURATIONS), STEADY_START + max(STEADY_DURATIONS))
    clean, _ = independent_stz.record(truth, VELOCITY, P_MPA, long, noise_mpa=0.0)
    rows = [score(truth, clean, d, s) for d in DURATIONS for s in range(args.seeds)]
    steady = [score(truth, clean, d, s, STEADY_START) for d in STEADY_DURATIONS for s in range(args.seeds)]
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    head = [
        "# STZ waveform chi-square at the true set against the cycle count",
        "",
        f"{PRESET} at {P_MPA:g} MPa and {VELOCITY:g} µm/s, records by an independent solver "
        "(benchmarks/independent_stz.py: scipy BDF, rtol 1e-10, 10 Hz) with "
        f"{NOISE_MPA:g} MPa noise, {args.seeds} noise seeds per duration; objective at the truth (no fit), "
        f"dof = residuals − {N_VARIED}; rejected: p < {stz_checks.P_REJECT:g} "
        f"(benchmarks/waveform_calibration.py, {wall:.0f} s wall, {cpu:.0f} s CPU).",
        "",
        "before: the mean cycle's covariance as the cycles' sample covariance, Marchenko–Pastur bulk "
        "floored at a quarter of the noise variance; after: plus the sampling-phase covariance "
        "(`stz_waveform.phase_covariance`) and the bulk floored at the interpolated noise, 2/3 of "
        "its variance (`stz_waveform.NOISE_FLOOR`). The rejection test applies from "
        f"{stz_checks.CALIBRATED_CYCLES} cycles on (`stz_checks.CALIBRATED_CYCLES`); below, the fit "
        "says the χ² is not calibrated and does not test the model.",
        "",
        "| duration [s] | cycles n | records | before: median χ²/dof | range | rejected "
        "| after: median χ²/dof | range | rejected |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    out = ROOT / "reports" / "waveform_calibration.md"
    split = [
        "",
        "After, split: the waveform residuals' χ² per grid point, and the median z of each catalogue "
        "statistic over the seeds (a z far from 0 at every count is a bias of the statistic, not of "
        "the covariance: the record's peak is read from noisy samples, the model's from clean ones).",
        "",
    ]
    ss = [
        "",
        f"Steady-state records: windows from {STEADY_START:g} s of the same run (the record starts "
        "in the middle of the stick-slip, as a lab record's late part does; the records above start "
        "from the paper's initial state and ring down over their first cycles, which the model, run "
        "longer and stacked after its first late cycle, averages over another window).",
        "",
        head[-2],
        head[-1],
    ]
    body = head + table_rows(rows) + split + parts_rows(rows) + ss + table_rows(steady, STEADY_DURATIONS)
    out.write_text("\n".join(body) + "\n")
    doc = {"rows": rows, "steady_rows": steady, "wall_s": wall, "cpu_s": cpu}
    out.with_suffix(".json").write_text(json.dumps(doc, indent=1))
    print(out.read_text())
    return 0 if all(math.isfinite(r["after"]["chi2_dof"]) for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
