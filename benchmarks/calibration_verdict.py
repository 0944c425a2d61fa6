"""Pick calibrated presets from a calibration log and write the verdict table.

Reads reports/calibration/paper_claims_log.jsonl (written by
`stzlab calibrate data/paper_claims.toml --log ...`), picks
  paper-calibrated      the set meeting the most claims (ties: lowest score),
  paper-calibrated-alt  the set with the lowest total score,
writes them as presets (stzlab/presets/*.json), re-evaluates every preset against the claims
with the current solver, and writes reports/calibration/verdict.{json,md} (the table that
docs/reproduction.md quotes). Usage: python benchmarks/calibration_verdict.py [--log PATH]
"""

import argparse
import json
import math
import pathlib

from stzlab.explore import calibrate as C
from stzlab.model.params import PRESET_DIR, load_params

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLAIMS = ROOT / "data" / "paper_claims.toml"


def n_met(rec):
    return sum(m == 0 for m in rec["misfits"].values())


def write_preset(name, rec, description):
    params = load_params("table1", rec["x"])
    doc = {"_description": description, "_source": "benchmarks/calibration_verdict.py from reports/calibration/",
           **{k: v for k, v in params.to_dict().items()}}
    (PRESET_DIR / f"{name}.json").write_text(json.dumps(doc, indent=2) + "\n")


def fmt(q, tg, per_run, slope):
    if tg.quantity == "recurrence_slope":
        return f"{slope:.3g}" if math.isfinite(slope) else "–"
    vals = [per_run[str(p)][tg.quantity] for p in tg.runs]
    return ", ".join("–" if not math.isfinite(v) else f"{v:.3g}" for v in vals)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--log", default=str(ROOT / "reports" / "calibration" / "paper_claims_log.jsonl"))
    args = ap.parse_args()
    recs = [r for r in C.read_log(args.log) if math.isfinite(r.get("score", math.inf))]
    best = max(recs, key=lambda r: (n_met(r), -r["score"]))
    alt = min(recs, key=lambda r: r["score"])
    write_preset("paper-calibrated", best, f"stzlab calibrate data/paper_claims.toml: the set meeting the most claims "
                 f"({n_met(best)} of {len(best['misfits'])}); see docs/reproduction.md")
    write_preset("paper-calibrated-alt", alt, f"stzlab calibrate data/paper_claims.toml: the set of lowest total misfit "
                 f"({n_met(alt)} of {len(alt['misfits'])} claims met); see docs/reproduction.md")
    claims = C.load_targets(CLAIMS)
    presets = ["table1", "table1-r0x10", "paper-calibrated", "paper-calibrated-alt"]
    results = {p: C.evaluate(load_params(p), claims) for p in presets}
    out = {"n_evaluations": len(C.read_log(args.log)), "presets": {}, "claims": []}
    for p in presets:
        out["presets"][p] = {"params": load_params(p).to_dict(), "score": results[p]["score"],
                             "met": {k: m == 0 for k, m in results[p]["misfits"].items()}}
    lines = ["| claim | paper | " + " | ".join(f"`{p}`" for p in presets) + " |", "|---|---|" + "---|" * len(presets)]
    for tg in claims.targets:
        bounds = f"{tg.lo:g}–{tg.hi:g}" if math.isfinite(tg.lo) and math.isfinite(tg.hi) else (
            f"≥ {tg.lo:g}" if math.isfinite(tg.lo) else f"≤ {tg.hi:g}")
        cells = []
        for p in presets:
            r = results[p]
            ok = r["misfits"][tg.name] == 0
            cells.append(f"{fmt(None, tg, r['per_run'], r['recurrence_slope'])} **{'met' if ok else 'not met'}**")
        runs = ", ".join(f"{x:g}" for x in tg.runs)
        lines.append(f"| {tg.name} ({tg.quantity} at {runs} MPa) | {bounds} | " + " | ".join(cells) + " |")
        out["claims"].append({"name": tg.name, "quantity": tg.quantity, "runs": list(tg.runs), "lo": tg.lo, "hi": tg.hi,
                              **{p: {"met": results[p]["misfits"][tg.name] == 0} for p in presets}})
    md = "\n".join(lines) + "\n"
    (ROOT / "reports" / "calibration" / "verdict.md").write_text(md)
    (ROOT / "reports" / "calibration" / "verdict.json").write_text(json.dumps(out, indent=1, default=float))
    print(md)
    for p in presets:
        print(p, "met", sum(out["presets"][p]["met"].values()), "of", len(claims.targets))


if __name__ == "__main__":
    main()
