"""A 64-point stability map: normal stress x load-point velocity for a preset.

Writes reports/sweep_map.csv, reports/sweep_map.png and reports/sweep_map.md (with the wall
time on this machine). Usage: python benchmarks/sweep_map.py [--params table1-r0x10] [--jobs 2]
"""

import argparse
import pathlib
import time

import numpy as np

from stzlab import data, plot
from stzlab.explore import sweep

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--params", default="table1-r0x10")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--duration", type=float, default=300.0)
    args = ap.parse_args()
    axes = {
        "normal_stress": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0],
        "velocity": [float(v) for v in np.round(np.geomspace(0.5, 200.0, 8), 3)],
    }
    pts = sweep.grid(axes, preset=args.params, duration=args.duration)
    t0 = time.perf_counter()
    table = sweep.run(pts, jobs=args.jobs)
    wall = time.perf_counter() - t0
    out = ROOT / "reports"
    data.write(table, out / "sweep_map.csv")
    ax = plot.regime_map(
        table,
        "normal_stress",
        "velocity",
        log_y=True,
        title=f"STZ regimes, preset {args.params} ({args.duration:g} s per point)",
    )
    plot.save(ax, out / "sweep_map.png")
    counts = table.regime.value_counts().to_dict()
    simulated_unstable = table.regime.isin(["periodic", "irregular", "few-events"])
    predicted_unstable = table.linear_prediction == "unstable"
    known = table.linear_prediction.isin(["stable", "unstable"])
    agree = int(((simulated_unstable == predicted_unstable) & known).sum())
    lines = [
        f"# Stability map: preset `{args.params}`\n",
        f"{len(table)} points (normal stress 1–8 MPa × load-point velocity 0.5–200 µm/s), {args.duration:g} s each, "
        f"{args.jobs} worker processes: **{wall:.1f} s wall time** on this 2-core machine. Regimes: {counts}.\n",
        "Made by `python benchmarks/sweep_map.py`; the same sweep from the command line is "
        "`stzlab sweep --axis normal_stress=1,2,...,8 --axis velocity=... --params "
        + args.params
        + " --out ... --map ...`.\n",
        f"**Linear stability from the STZ→RSF mapping** (unstable when B − A > 0 and the loading stiffness "
        f"(G/p)/((1+r)h) is below k_c = (B − A)/(p h L), `sweep.linear_stability`) agrees with the simulated "
        f"regime at {agree} of {int(known.sum())} points.\n",
        "![regime map](sweep_map.png)\n",
        "| normal stress [MPa] | velocity [µm/s] | regime | events | recurrence [s] | stress drop [MPa] | k/k_c | linear prediction |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for _, r in table.iterrows():
        lines.append(
            f"| {r.normal_stress:g} | {r.velocity:g} | {r.regime} | {r.n_events} | {r.recurrence:.3g} | "
            f"{r.stress_drop:.3g} | {r.k_over_kc:.3g} | {r.linear_prediction} |"
        )
    (out / "sweep_map.md").write_text("\n".join(lines) + "\n")
    print(f"{len(table)} points in {wall:.1f} s: {counts}; linear prediction agrees at {agree}/{int(known.sum())}")


if __name__ == "__main__":
    main()
