"""What `paper-calibrated` is: eq (10) time scales, its regime map and the Figs 6 / 8 trade-off.

Writes reports/preset_regimes.md and .json (and reports/preset_regimes.png):
1. tau_f = r0 sqrt(p) and xi0 = p1/p at 8 MPa for Table 1 and the preset (eq (10)), and the
   plastic rate 1/tau_f at which the frictional noise switches on, over the imposed rate.
2. A regime map over normal stress x load-point velocity (stzlab.explore.sweep) with k/k_c
   (loading stiffness over the critical stiffness of the STZ->RSF mapping, 1 at the stability
   boundary) at each point, and the preset's distance to the boundary at 8 MPa, 5 µm/s.
3. Figs 6 and 8 under a constant r and under r ∝ p (r = p / 8 MPa, natural if r is the layer's
   stiffness over the machine's, G ∝ p): the Δχ spread over 4-8 MPa (claim: < 0.2) and the
   slope of the mean recurrence against p (claim: < 0), for the preset and for one-at-a-time
   changes of r0, p1, B, chi2, eps1, mu2 by x0.8 and x1.25.
Usage: python benchmarks/preset_regimes.py [--preset paper-calibrated] [--jobs 1]
"""

import argparse
import json
import math
import pathlib
import time

import numpy as np

from stzlab import data, plot
from stzlab.events.stats import recurrence_slope
from stzlab.explore import sweep
from stzlab.loading import constant_rate
from stzlab.model.presets import load_params
from stzlab.paper import measures, protocols

ROOT = pathlib.Path(__file__).resolve().parents[1]
PRESSURES = (4.0, 5.0, 6.0, 7.0, 8.0)
CHANGES = ("r0", "p1", "B", "chi2", "eps1", "mu2")
FACTORS = (0.8, 1.25)
#: r constant (the preset's) or ∝ p, with r at 8 MPa of 1 (the preset's) or 2.5 (docs/model.md §2: 0.625-2.5 at 2-8 MPa)
R_MODES = {"constant": None, "r ∝ p, r(8 MPa) = 1": 1.0, "r ∝ p, r(8 MPa) = 2.5": 2.5}


def eq10(preset, p_mpa=8.0, velocity=5.0):
    """tau_f [s], xi0 and (1/tau_f)/imposed rate at p for a preset (eq (10))."""
    par = load_params(preset)
    p = p_mpa * 1e6
    tau_f = par.r0 * math.sqrt(p)
    return {"tau_f_s": tau_f, "xi0": par.p1 / p, "onset_over_imposed": (1 / tau_f) / (velocity * 1e-6 / par.h)}


def fig6_fig8(preset, overrides, r_at_8):
    """(Δχ spread, recurrence slope [s/MPa], {p: recurrence}) over PRESSURES; ``r_at_8``: None
    for the preset's constant r, else r = r_at_8 p / 8 MPa (r ∝ p)."""
    dchi, rec = {}, {}
    for p in PRESSURES:
        ov = dict(overrides)
        if r_at_8 is not None:
            ov["r"] = r_at_8 * p / 8.0
        run = protocols.simulate_run(preset, constant_rate(velocity=5.0, normal_stress=p, duration=200.0), 0.02, ov)
        st = measures.late_stats(run)
        dchi[p], rec[p] = st["chi_drop"], st["recurrence"]
    vals = np.array(list(dchi.values()))
    spread = (
        float((vals.max() - vals.min()) / vals.mean()) if np.all(np.isfinite(vals)) and vals.mean() > 0 else math.nan
    )
    slope = recurrence_slope(list(rec), list(rec.values()))
    return spread, float(slope), rec


def regime_map(preset, jobs):
    axes = {
        "normal_stress": [1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0],
        "velocity": [2.0, 3.0, 4.0, 5.0, 5.81, 6.5, 8.0, 12.0, 20.0],
    }
    table = sweep.run(sweep.grid(axes, preset=preset, duration=200.0), jobs=jobs, progress=False)
    ax = plot.regime_map(table, "normal_stress", "velocity", log_y=True, title=f"STZ regimes, {preset} (200 s)")
    ax.plot([8.0], [5.0], "*", color="k", ms=12, label="the paper's operating point")
    plot.save(ax, ROOT / "reports" / "preset_regimes.png")
    return table


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default=protocols.CALIBRATED)
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args()
    t0, c0 = time.perf_counter(), time.process_time()
    doc = {"eq10": {name: eq10(name) for name in ("table1", args.preset)}}
    table = regime_map(args.preset, args.jobs)
    data.write(table, ROOT / "reports" / "preset_regimes.csv")
    here = table[(table.normal_stress == 8.0) & (table.velocity == 5.0)].iloc[0]
    doc["operating_point"] = {"k_over_kc": float(here.k_over_kc), "regime": str(here.regime)}
    rows = []
    for label, r_at_8 in R_MODES.items():
        for name, factor in [("", 1.0)] + [(n, f) for n in CHANGES for f in FACTORS]:
            ov = {name: getattr(load_params(args.preset), name) * factor} if name else {}
            spread, slope, rec = fig6_fig8(args.preset, ov, r_at_8)
            rows.append(
                {
                    "r": label,
                    "change": f"{name} x{factor:g}" if name else "none",
                    "chi_spread": spread,
                    "recurrence_slope": slope,
                    "recurrence_4": rec[4.0],
                    "recurrence_8": rec[8.0],
                    "both": bool(spread < 0.2 and slope < 0),
                }
            )
    doc["tradeoff"] = rows
    doc["wall_s"], doc["cpu_s"] = time.perf_counter() - t0, time.process_time() - c0
    (ROOT / "reports" / "preset_regimes.json").write_text(json.dumps(doc, indent=1, default=str) + "\n")
    write_md(args.preset, doc, table)
    print(f"done in {doc['wall_s']:.0f} s wall, {doc['cpu_s']:.0f} s CPU")


def write_md(preset, doc, table):
    e = doc["eq10"]
    lines = [
        f"# What `{preset}` is: eq (10) time scales, regimes, the Figs 6/8 trade-off\n",
        (
            f"Made by `python benchmarks/preset_regimes.py` ({doc['wall_s']:.0f} s wall, {doc['cpu_s']:.0f} s CPU on the "
            "shared 2-core machine).\n"
        ),
        "## Eq (10) at 8 MPa\n",
        "| preset | τf = r0 √p [s] | ξ0 = p1/p | (1/τf) / imposed rate |",
        "|---|---|---|---|",
    ]
    lines += [f"| {n} | {v['tau_f_s']:.3g} | {v['xi0']:.3g} | {v['onset_over_imposed']:.3g} |" for n, v in e.items()]
    op = doc["operating_point"]
    lines += [
        "",
        "## Regime map (σn × v)\n",
        "![regime map](preset_regimes.png)\n",
        (
            f"At 8 MPa, 5 µm/s: regime {op['regime']}, k/k_c = {op['k_over_kc']:.3g} (1 = the linear stability "
            "boundary; below 1 unstable).\n"
        ),
        "| σn [MPa] | v [µm/s] | regime | events | recurrence [s] | k/k_c |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r.normal_stress:g} | {r.velocity:g} | {r.regime} | {r.n_events} | {r.recurrence:.3g} | {r.k_over_kc:.3g} |"
        for _, r in table.iterrows()
    ]
    lines += [
        "",
        "## Figs 6 and 8: Δχ spread (claim < 0.2) against the recurrence trend (claim: slope < 0)\n",
        "| r | change | Δχ spread | recurrence slope [s/MPa] | recurrence 4 / 8 MPa [s] | both claims |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['r']} | {r['change']} | {r['chi_spread']:.3g} | {r['recurrence_slope']:.3g} | "
        f"{r['recurrence_4']:.3g} / {r['recurrence_8']:.3g} | {'yes' if r['both'] else 'no'} |"
        for r in doc["tradeoff"]
    ]
    n_both = sum(r["both"] for r in doc["tradeoff"])
    lines += [
        "",
        "nan: no stick-slip (or fewer than 2 late events) at one of 4-8 MPa, so neither claim holds there.",
        "",
        f"Sets meeting both claims: {n_both} of {len(doc['tradeoff'])}.",
    ]
    (ROOT / "reports" / "preset_regimes.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
