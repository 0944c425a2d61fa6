"""Evidence for docs/model.md §9: regimes of Table 1 as printed and of the r0 x10 variant.

Runs the STZ model at 2, 4, 6, 8 MPa (5 µm/s, h = 500 µm) and reports, per run: the number of
model-native slip events, mean recurrence [s], mean stress drop [MPa], mean thickness drop
[µm] and the final state. Writes reports/table1_regimes.md and .json.
Usage: python benchmarks/table1_regimes.py [--method Radau] [--duration 300]
"""

import argparse
import json
import pathlib
import time

import numpy as np

from stzlab import loading as L
from stzlab.integrate import simulate
from stzlab.model.presets import load_params

ROOT = pathlib.Path(__file__).resolve().parents[1]


def event_stats(res):
    ev = res.events
    if len(ev) == 0:
        return dict(n_events=0, recurrence=None, stress_drop=None, thickness_drop=None)
    tb = res.table()
    drops, thick = [], []
    for on, end in zip(ev.t_onset, ev.t_end):
        i0, i1 = np.searchsorted(tb.time, [on, end])
        w = tb.iloc[max(i0 - 2, 0) : i1 + 3]
        drops.append(w.shear_stress.max() - w.shear_stress.min())
        thick.append(w.layer_thickness.max() - w.layer_thickness.min())
    rec = np.diff(ev.t_onset)
    return dict(
        n_events=len(ev),
        recurrence=float(rec[1:].mean()) if len(rec) > 1 else (float(rec[0]) if len(rec) else None),
        stress_drop=float(np.mean(drops[1:] or drops)),
        thickness_drop=float(np.mean(thick[1:] or thick)),
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--method", default="Radau")
    ap.add_argument("--duration", type=float, default=300.0)
    args = ap.parse_args()
    rows = []
    cases = [("table1", {"r": r}) for r in (0.0, 1.0, 10.0)] + [("table1-r0x10", {})]
    for preset, over in cases:
        for p_mpa in (2, 4, 6, 8):
            params = load_params(preset, over)
            t0 = time.perf_counter()
            res = simulate(
                params,
                L.constant_rate(velocity=5.0, normal_stress=p_mpa, duration=args.duration),
                dt=2e-3,
                method=args.method,
            )
            row = dict(
                preset=preset,
                r=params.r,
                r0=params.r0,
                p_MPa=p_mpa,
                ok=res.ok,
                wall_s=time.perf_counter() - t0,
                mu_end=float(res.y[-1, 0]),
                chi_end=float(res.y[-1, 1]),
                **event_stats(res),
            )
            rows.append(row)
            print(row, flush=True)
    (ROOT / "reports").mkdir(exist_ok=True)
    (ROOT / "reports" / "table1_regimes.json").write_text(json.dumps(rows, indent=1))
    fmt = lambda v: "–" if v is None else f"{v:.4g}"
    lines = [
        "# Regimes of Table 1 as printed (r = 0, 1, 10) and of r0 x10 (r = 1)\n",
        f"{args.duration:g} s at 5 µm/s (gdot = 1e-2 /s), method {args.method}; events are model-native "
        "(gdot_pl crossing the imposed rate with a peak above 2x). Recurrence, drops: means over events after the first.\n",
        "| preset | r | p [MPa] | events | recurrence [s] | stress drop [MPa] | thickness drop [µm] | mu at end | chi at end |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['preset']} | {r['r']:g} | {r['p_MPa']} | {r['n_events']} | {fmt(r['recurrence'])} | "
            f"{fmt(r['stress_drop'])} | {fmt(r['thickness_drop'])} | {r['mu_end']:.5f} | {r['chi_end']:.5f} |"
        )
    (ROOT / "reports" / "table1_regimes.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
