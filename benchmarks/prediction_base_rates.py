"""Quantities the calibration logs lack, for the base rates of the claim tables' predictions.

The calibration logs (reports/calibration/) hold per-run event statistics of every evaluated
set, but not the plastic rate, the loading slopes or the slip duration that Figs 4 and 7
predict. This script takes the logged sets that meet the regime targets of
``paper-calibrated`` (stick-slip at 4-8 MPa, steady sliding at 2 MPa, recurrence 10-20 s at
8 MPa; stzlab.paper.base_rates), reruns each at 8 MPa and 5 µm/s for 200 s (the Fig 7 run,
full model, output every 0.01 s) and logs per set: peak and minimum stick-phase plastic rate
over the imposed rate, the fraction of stick time with gdot_pl >= gdot/10, the stick over
initial loading slope and the mean slip duration of the late events. Writes
reports/calibration/prediction_log.jsonl.gz, read by stzlab.paper.base_rates.
With ``--pool`` the sets of the pool (base_rates.pool) are rerun, their rows replaced, with
also the recurrence's velocity exponent at 8 MPa (Fig 8's 1/v check, 4-6.5 µm/s). With
``--missing`` only the target-meeting sets the prediction log lacks are rerun (e.g. those
of a newly logged box, reports/calibration/neighbourhood_log.jsonl.gz) and appended to the
rows it has. With ``--fig4`` the pool's sets are rerun at 4, 6 and 8 MPa (5 µm/s, 200 s, the
Fig 4 runs) and Fig 4's shape quantities (measures.stick_shape: softening, trough_spread,
drop_spread and their per-pressure values under "fig4") are added to their rows, the other
quantities kept.
Usage: python benchmarks/prediction_base_rates.py [--limit N] [--missing] [--pool] [--fig4]
"""

import argparse
import gzip
import json
import math
import pathlib
import time

import numpy as np

from stzlab.events.stats import late
from stzlab.loading import constant_rate
from stzlab.paper import base_rates, measures, protocols

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "calibration" / "prediction_log.jsonl.gz"


def quantities(values):
    """The Fig 4 / Fig 7 quantities of one set ({symbol: value} over Table 1) at 8 MPa,
    5 µm/s, 200 s."""
    load = constant_rate(velocity=5.0, normal_stress=8.0, duration=200.0)
    run = protocols.simulate_run(None, load, 0.01, values)
    s = measures.plastic_rate_stats(run)
    out = {
        "peak_rate_ratio": s["peak_ratio"],
        "min_rate_ratio": s["min_ratio"],
        "fraction_above_tenth": s["fraction_above_tenth"],
    }
    if len(run.catalogue) >= 2:
        a, b = measures.loading_slopes(run)
        out["slope_ratio"] = b / a
    lc = late(run.catalogue)
    out["slip_duration"] = float((lc.t_end - lc.t_onset).mean()) if len(lc) else math.nan
    return out


#: load-point velocities [µm/s] of Fig 8's 1/v check at 8 MPa (its notebook: 4, 5, the record's, 6.5)
VELOCITIES = (4.0, 5.0, 5.81, 6.5)


def velocity_exponent(values):
    """Least-squares exponent of log recurrence against log velocity at 8 MPa over VELOCITIES,
    200 s runs (Fig 8's "recurrence ~ 1/v", paper.velocity_dependence_claim); NaN with fewer
    than two finite recurrences."""
    rec = {}
    for v in VELOCITIES:
        run = protocols.simulate_run(None, constant_rate(velocity=v, normal_stress=8.0, duration=200.0), 0.01, values)
        r = measures.late_stats(run)["recurrence"]
        if math.isfinite(r) and r > 0:
            rec[v] = r
    return float(np.polyfit(np.log(list(rec)), np.log(list(rec.values())), 1)[0]) if len(rec) >= 2 else math.nan


#: normal stresses [MPa] of Fig 4's predictions (its stick-slip panels, 4-8 MPa)
FIG4_PRESSURES = (4.0, 6.0, 8.0)


def fig4_shape(values):
    """Fig 4's shape quantities of one set (measures.stick_shape: softening, trough and drop
    spreads, and the per-pressure values) from 200 s runs at 4, 6, 8 MPa and 5 µm/s, output
    every 0.01 s (the Fig 4 scene's runs, full model)."""
    runs = {
        p: protocols.simulate_run(None, constant_rate(velocity=5.0, normal_stress=p, duration=200.0), 0.01, values)
        for p in FIG4_PRESSURES
    }
    shape = measures.stick_shape(runs)
    per_p = {"curvature": shape.curvature, "trough": shape.trough, "drop": shape.drop}
    return {**shape.quantities(), "fig4": {k: {f"{p:g}": v for p, v in d.items()} for k, d in per_p.items()}}


def _logged_rows():
    """The rows of the prediction log as it is ([] when there is none)."""
    if not OUT.is_file():
        return []
    with gzip.open(OUT, "rt", encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]


def _key(base, x):
    return json.dumps([base, x], sort_keys=True)


def _write(rows):
    with gzip.open(OUT, "wt", encoding="utf-8") as fh:
        for r in rows:
            fh.write(json.dumps(r) + "\n")


def add_fig4(limit=0):
    """Rerun the pool's sets at 4, 6, 8 MPa and merge Fig 4's shape quantities into their rows
    of the prediction log (a row for a pool set the log lacks is added)."""
    met = base_rates.preset_met(protocols.CALIBRATED)
    sets = [(s.base, s.x) for s in base_rates.pool(met)][: limit or None]
    rows = _logged_rows()
    index = {_key(r.get("base") or {}, r.get("x") or {}): r for r in rows}
    t0, c0 = time.perf_counter(), time.process_time()
    for base, x in sets:
        row = index.get(_key(base, x))
        if row is None:
            row = {"kind": "prediction", "base": base, "x": x, "targets_met": sorted(met), "quantities": {}}
            rows.append(row)
            index[_key(base, x)] = row
        try:
            row["quantities"].update(fig4_shape({**base, **x}))
        except Exception as exc:  # noqa: BLE001  (a failed integration is logged, not fatal)
            row["quantities"]["fig4_failed"] = str(exc)[:200]
    _write(rows)
    print(
        f"{len(sets)} pool sets rerun at {FIG4_PRESSURES} MPa in {time.perf_counter() - t0:.0f} s wall, "
        f"{time.process_time() - c0:.0f} s CPU -> {OUT.relative_to(ROOT)}"
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--missing", action="store_true", help="rerun only the sets the log lacks; keep its rows")
    ap.add_argument("--pool", action="store_true", help="rerun the pool's sets with the velocity exponent")
    ap.add_argument("--fig4", action="store_true", help="add Fig 4's shape quantities to the pool's rows")
    args = ap.parse_args()
    if args.fig4:
        return add_fig4(args.limit)
    met = base_rates.preset_met(protocols.CALIBRATED)
    sets = base_rates.meeting_sets(met)
    if args.pool:
        sets = [(s.base, s.x) for s in base_rates.pool(met)]
    kept = _logged_rows() if (args.missing or args.pool) else []
    if args.pool:
        redo = {_key(b, x) for b, x in sets}
        kept = [r for r in kept if _key(r.get("base") or {}, r.get("x") or {}) not in redo]
    have = {_key(r.get("base") or {}, r.get("x") or {}) for r in kept}
    sets = [(b, x) for b, x in sets if _key(b, x) not in have]
    if args.limit:
        sets = sets[: args.limit]
    t0, c0 = time.perf_counter(), time.process_time()
    rows = list(kept)
    for n, (base, x) in enumerate(sets, 1):
        try:
            q = quantities({**base, **x})
            if args.pool:
                q["velocity_exponent"] = velocity_exponent({**base, **x})
        except Exception as exc:  # noqa: BLE001  (a failed integration is logged, not fatal)
            q = {"failed": str(exc)[:200]}
        rows.append({"kind": "prediction", "base": base, "x": x, "targets_met": sorted(met), "quantities": q})
        if n % 50 == 0 or args.missing:
            print(f"{n}/{len(sets)} {time.perf_counter() - t0:.0f} s", flush=True)
    _write(rows)
    print(
        f"{len(rows) - len(kept)} sets rerun ({len(kept)} kept) in {time.perf_counter() - t0:.0f} s wall, {time.process_time() - c0:.0f} s CPU -> "
        f"{OUT.relative_to(ROOT)}; calibrated on {sorted(base_rates.calibrated_on(protocols.CALIBRATED))}"
    )


if __name__ == "__main__":
    main()
