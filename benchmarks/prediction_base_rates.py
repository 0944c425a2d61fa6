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
With ``--missing`` only the target-meeting sets the prediction log lacks are rerun (e.g. those
of a newly logged box, reports/calibration/neighbourhood_log.jsonl.gz) and appended to the
rows it has.
Usage: python benchmarks/prediction_base_rates.py [--limit N] [--missing]
"""

import argparse
import gzip
import json
import math
import pathlib
import time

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


def _logged_rows():
    """The rows of the prediction log as it is ([] when there is none)."""
    if not OUT.is_file():
        return []
    with gzip.open(OUT, "rt", encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]


def _key(base, x):
    return json.dumps([base, x], sort_keys=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--missing", action="store_true", help="rerun only the sets the log lacks; keep its rows")
    args = ap.parse_args()
    met = base_rates.preset_met(protocols.CALIBRATED)
    sets = base_rates.meeting_sets(met)
    kept = _logged_rows() if args.missing else []
    have = {_key(r.get("base") or {}, r.get("x") or {}) for r in kept}
    sets = [(b, x) for b, x in sets if _key(b, x) not in have]
    if args.limit:
        sets = sets[: args.limit]
    t0, c0 = time.perf_counter(), time.process_time()
    rows = list(kept)
    for n, (base, x) in enumerate(sets, 1):
        try:
            q = quantities({**base, **x})
        except Exception as exc:  # noqa: BLE001  (a failed integration is logged, not fatal)
            q = {"failed": str(exc)[:200]}
        rows.append({"kind": "prediction", "base": base, "x": x, "targets_met": sorted(met), "quantities": q})
        if n % 50 == 0 or args.missing:
            print(f"{n}/{len(sets)} {time.perf_counter() - t0:.0f} s", flush=True)
    with gzip.open(OUT, "wt", encoding="utf-8") as fh:
        for r in rows:
            fh.write(json.dumps(r) + "\n")
    print(
        f"{len(rows) - len(kept)} sets rerun ({len(kept)} kept) in {time.perf_counter() - t0:.0f} s wall, {time.process_time() - c0:.0f} s CPU -> "
        f"{OUT.relative_to(ROOT)}; calibrated on {sorted(base_rates.calibrated_on(protocols.CALIBRATED))}"
    )


if __name__ == "__main__":
    main()
