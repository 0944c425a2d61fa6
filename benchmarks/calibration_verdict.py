"""Presets, Pareto table, conflict figures and verdict from a staged calibration log.

Reads reports/calibration/staged_log.jsonl (written by `stzlab calibrate data/paper_claims.toml
--log ...`), start_log.jsonl and the logs of benchmarks/paper_calibrated_search.py (their best
sets are re-evaluated in full), re-scores every record against the targets file as it is now,
and writes
  stzlab/presets/paper-calibrated.json   the set of lowest criterion (graded total of the targets
                                         + 2 per identifiable change) among those keeping Fig 4's
                                         regime and the 8 MPa recurrence, with at most 4
                                         identifiable changes and no flag (model.ranges.preset_flags),
  reports/calibration/pareto.{md,json}   the graded Pareto table (distance x identifiable changes,
                                         with targets and predictions met),
  reports/calibration/conflict_*.png     thickness drop against recurrence, and Δχ spread against
                                         thickness drop, over every set that stick-slips at 4-8 MPa,
  reports/calibration/verdict.{md,json}  every shipped preset against every claim (current solver),
  reports/calibration/search.md          stages, evaluations, rates, screening audit.
Usage: python benchmarks/calibration_verdict.py [--log PATH] [--audit N]
"""

import argparse
import dataclasses
import json
import math
import pathlib
import random
import sys

from stzlab.explore import calibrate as C
from stzlab.explore import calibration_log as L
from stzlab.explore import stages as S
from stzlab.explore.records import Evaluation, Rate, Stop
from stzlab.model.presets import PRESET_DIR, load_params, presets
from stzlab.model.ranges import preset_flags

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "reports" / "calibration"
CLAIMS = ROOT / "data" / "paper_claims.toml"
PAPER, RECORD = "paper", "psu-glass-beads-8mpa"
SS_RUNS = ("4.0", "6.0", "8.0")
#: the regime claims `paper-calibrated` must keep (Fig 4: where it stick-slips, and how often)
CORE = ("stick-slip at 4-8 MPa", "steady sliding at 2 MPa and below", "recurrence 10-20 s at 8 MPa")
#: at most this many identifiable changes from Table 1 in `paper-calibrated` (issue 22)
MAX_CHANGES = 4
SEARCH_DIR = OUT / "paper_calibrated_search"
#: relative margin inside the 10-20 s band asked of the 8 MPa recurrence of `paper-calibrated`: the calibration's radau5 at rtol 1e-6 and the native catalogue against scipy at
#: 1e-8 and the lab detector differ by a few tenths of a percent; a set on the edge is fragile
MARGIN = 0.03
#: best sets of each search log re-evaluated in full
TOP_PER_SEARCH = 4


@dataclasses.dataclass(frozen=True)
class Rescored(Evaluation):
    """An evaluation re-scored against the targets as they are now, with its set's flags."""

    flags: tuple = ()


def valid(recs):
    return [r for r in recs if isinstance(r, Evaluation) and math.isfinite(r.score)]


def rescore(r, claims):
    """Re-score a logged record against ``claims`` (no re-simulation): misfits, distances, the
    identifiable changes, the criterion and the flags of its set."""
    params = load_params(S.REFERENCE, r.x)
    score = C.score(r.per_run, claims)
    n_changed, dist = S.distance(params)
    fields = {f.name: getattr(r, f.name) for f in dataclasses.fields(Evaluation)}
    fields.update({f.name: getattr(score, f.name) for f in dataclasses.fields(score)})
    fields.update(n_changed=n_changed, distance=dist, criterion=S.criterion(score.score, n_changed))
    return Rescored(**fields, flags=tuple(preset_flags(params)))


def _run_value(r, key, quantity):
    """A per-run quantity of record ``r``, NaN when the run is missing."""
    return r.per_run[key].value(quantity) if key in r.per_run else math.nan


def mean_thickness(r):
    th = [_run_value(r, k, "thickness_drop") for k in SS_RUNS]
    return sum(th) / 3 if all(map(math.isfinite, th)) else math.inf


def robust(r, margin=MARGIN):
    """Every CORE claim met, the recurrence at 8 MPa (the target) inside 10-20 s shrunk by
    ``margin`` (relative): a set on the edge of the band would pass or fail with the solver.
    The recurrences at 4 and 6 MPa are predictions and take no part."""
    v = _run_value(r, "8.0", "recurrence")
    core_met = all(c in r.misfits and r.misfits[c] == 0 for c in CORE)
    return core_met and math.isfinite(v) and 10 * (1 + margin) <= v <= 20 * (1 - margin)


def choose_calibrated(recs):
    """Lowest criterion, then mean thickness drop closest to 12 µm, among the unflagged sets
    with at most MAX_CHANGES identifiable changes that meet every CORE claim with a margin."""
    pool = [r for r in recs if not r.flags and r.n_changed <= MAX_CHANGES and robust(r)]
    if not pool:
        sys.exit("no unflagged set with at most 4 identifiable changes meets Fig 4's regime and the 8 MPa recurrence")
    return min(pool, key=lambda r: (r.criterion, abs(mean_thickness(r) - 12.0)))


def search_records(paths, claims, top=TOP_PER_SEARCH):
    """The best ``top`` sets (by their logged objective) of each paper_calibrated_search log,
    evaluated in full as calibration records (stage 'nm:<varied names>')."""
    out = []
    for path in paths:
        recs = [r for r in L.read_lines(path) if "objective" in r and "per_run" in r]  # that script's own JSON
        for i, r in enumerate(sorted(recs, key=lambda r: r["objective"])[:top]):
            task = S.Task(f"nm:{','.join(r['x'])}", "nm", i, r["x"], S.REFERENCE, {}, claims, True, C.SOLVER)
            out.append(S.evaluate_point(task))
    return out


def changed(rec):
    ref = load_params(S.REFERENCE)
    return {k: v for k, v in rec.x.items() if abs(v - getattr(ref, k)) > 1e-9 * abs(getattr(ref, k))}


def write_preset(name, rec, description, calibrated_on):
    params = load_params(S.REFERENCE, rec.x)
    doc = {
        "_description": description,
        "_source": "benchmarks/calibration_verdict.py from reports/calibration/ "
        "(searches: benchmarks/paper_calibrated_search.py)",
        "_calibrated_on": list(calibrated_on),
        **params.to_dict(),
    }
    (PRESET_DIR / f"{name}.json").write_text(json.dumps(doc, indent=2) + "\n")


def fmt_changes(rec):
    return ", ".join(f"{k} = {v:.4g}" for k, v in changed(rec).items()) or "(Table 1)"


def graded_front(recs):
    """Per number of identifiable changes the set of lowest graded distance (score), kept when
    no set with fewer changes is as close."""
    cells = {}
    for r in recs:
        if r.n_changed not in cells or r.score < cells[r.n_changed].score:
            cells[r.n_changed] = r
    front, best = [], math.inf
    for n in sorted(cells):
        if cells[n].score < best:
            front.append(cells[n])
            best = cells[n].score
    return front


def pareto_table(recs, n_targets, n_predictions):
    lines = [
        "| graded distance (Σ misfit² of targets) | identifiable changes | criterion | targets met | "
        "predictions met | mean Δh 4-8 MPa [µm] | flags | changes | stage |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    rows = []
    for title, pool in (("unflagged sets", [r for r in recs if not r.flags]), ("all sets", recs)):
        lines.append(f"| **front over {title}** | | | | | | | | |")
        for r in graded_front(pool):
            lines.append(
                f"| {r.score:.3g} | {r.n_changed} | {r.criterion:.3g} | {r.n_met} of {n_targets} | "
                f"{r.predictions_met} of {n_predictions} | {mean_thickness(r):.1f} | "
                f"{len(r.flags) or '–'} | {fmt_changes(r)} | {r.stage} |"
            )
            rows.append(
                {
                    "front": title,
                    "score": r.score,
                    "n_changed": r.n_changed,
                    "criterion": r.criterion,
                    "targets_met": r.n_met,
                    "predictions_met": r.predictions_met,
                    "flags": r.flags,
                    "x": r.x,
                    "stage": r.stage,
                }
            )
    return "\n".join(lines) + "\n", rows


def stick_slip_points(recs):
    """(recurrence, thickness drop, Δχ spread, changes) of sets with >= 3 late events at 4, 6, 8 MPa."""
    pts = []
    for r in recs:
        pr = r.per_run
        if all(k in pr and pr[k].n_events >= 3 for k in SS_RUNS):
            rec = [pr[k].recurrence for k in SS_RUNS]
            th = [pr[k].thickness_drop for k in SS_RUNS]
            chi = [pr[k].chi_drop for k in SS_RUNS]
            if all(map(math.isfinite, rec + th + chi)):
                pts.append(
                    (sum(rec) / 3, sum(th) / 3, C.cross_run("chi_drop_spread", list(zip((4, 6, 8), chi))), r.n_changed)
                )
    return pts


def conflict_figures(pts, marked):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = {}
    for name, (ix, iy), (xl, yl), (xband, yband) in (
        (
            "conflict_thickness_recurrence",
            (0, 1),
            ("mean recurrence at 4-8 MPa [s]", "mean thickness drop [µm]"),
            ((10, 20), (9, 15)),
        ),
        (
            "conflict_chi_spread_thickness",
            (1, 2),
            ("mean thickness drop [µm]", "Δχ spread across 4-8 MPa, (max-min)/mean"),
            ((9, 15), (0, 0.25)),
        ),
    ):
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        sc = ax.scatter(
            [p[ix] for p in pts], [p[iy] for p in pts], c=[p[3] for p in pts], cmap="viridis", s=9, vmin=0, vmax=15
        )
        fig.colorbar(sc, ax=ax, label="parameters changed from Table 1")
        ax.axvspan(*xband, color="tab:orange", alpha=0.15, label="paper's band")
        ax.axhspan(*yband, color="tab:orange", alpha=0.15)
        for label, p in marked.items():
            ax.plot(p[ix], p[iy], "r*", ms=12)
            ax.annotate(label, (p[ix], p[iy]), fontsize=8, xytext=(4, 4), textcoords="offset points")
        ax.set(xlabel=xl, ylabel=yl, xscale="log", yscale="log" if iy != 2 else "linear")
        ax.set_title(f"{len(pts)} evaluated sets that stick-slip at 4-8 MPa", fontsize=10)
        ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        fig.savefig(OUT / f"{name}.png", dpi=120)
        plt.close(fig)
        figs[name] = f"{name}.png"
    return figs


def audit_screen(recs, claims, n, seed=0):
    """Integrate ``n`` screened runs anyway: how often had the prediction been right (no late events)?"""
    screened = [(r, k) for r in recs for k, q in r.per_run.items() if q.screened]
    random.Random(seed).shuffle(screened)
    agree = 0
    for r, key in screened[:n]:
        p, v = claims.runs[key]
        q = C.run_quantities(load_params(S.REFERENCE, r.x), p, claims, v)
        agree += q.n_events == 0
    return {"screened_runs": len(screened), "audited": min(n, len(screened)), "agree": agree}


def verdict(claims, names):
    results = {p: C.evaluate(load_params(p), claims) for p in names}
    lines = [
        "| claim | group | role | bounds | " + " | ".join(f"`{p}`" for p in names) + " |",
        "|---|---|---|---|" + "---|" * len(names),
    ]
    for tg in claims.targets:
        cells = []
        for p in names:
            r = results[p]
            if tg.quantity in C.CROSS_RUN:
                v = r.cross[tg.name]
                shown = "–" if not math.isfinite(v) else f"{v:.3g}"
            else:
                vals = [r.per_run[k].value(tg.quantity) for k in tg.run_keys]
                shown = ", ".join("–" if not math.isfinite(v) else f"{v:.3g}" for v in vals)
            d = r.distances[tg.name]
            dist = "" if d == 0 else (" (d –)" if not math.isfinite(d) else f" (d {d:+.2g})")
            cells.append(f"{shown} **{'met' if r.misfits[tg.name] == 0 else 'not met'}**{dist}")
        lo, hi = tg.lo, tg.hi
        bounds = (
            f"{lo:g}–{hi:g}"
            if math.isfinite(lo) and math.isfinite(hi)
            else (f"≥ {lo:g}" if math.isfinite(lo) else f"≤ {hi:g}")
        )
        lines.append(
            f"| {tg.name} | {tg.group} | {tg.role} | {bounds} {C.QUANTITIES[tg.quantity]} | " + " | ".join(cells) + " |"
        )
    lines.append(
        "| **claims met (paper, record)** | | | | "
        + " | ".join(f"{_met(results[p], PAPER)}, {_met(results[p], RECORD)}" for p in names)
        + " |"
    )
    return results, "\n".join(lines) + "\n"


def _met(rec, group):
    return rec.met[group] if group in rec.met else 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument(
        "--log",
        action="append",
        default=None,
        help="calibration log(s); default reports/calibration/staged_log.jsonl and start_log.jsonl "
        "(or their committed .jsonl.gz copies)",
    )
    ap.add_argument(
        "--search-log",
        action="append",
        default=None,
        help="paper_calibrated_search.py log(s); default reports/calibration/paper_calibrated_search/*",
    )
    ap.add_argument("--audit", type=int, default=60, help="screened runs to integrate anyway")
    args = ap.parse_args()
    claims = C.load_targets(CLAIMS)
    logs = args.log or [
        str(p if p.exists() else p.with_suffix(".jsonl.gz"))
        for p in (OUT / "staged_log.jsonl", OUT / "start_log.jsonl")
        if p.exists() or p.with_suffix(".jsonl.gz").exists()
    ]
    all_recs = [r for log in logs for r in L.read_log(log)]
    all_recs += search_records(args.search_log or sorted(SEARCH_DIR.glob("*.jsonl*")), claims)
    recs = [rescore(r, claims) for r in valid(all_recs)]  # against the targets file as it is now
    n_targets = sum(t.role == "target" for t in claims.targets)
    n_predictions = len(claims.targets) - n_targets
    best = choose_calibrated(recs)
    fitted = [t.name for t in claims.targets if t.role == "target"]
    write_preset(
        "paper-calibrated",
        best,
        (
            f"Table 1 with {best.n_changed} identifiable changes ({fmt_changes(best)}): the lowest criterion (graded "
            f"distance to the targets + {S.CHANGE_PENALTY:g} per change) among unflagged sets with at most {MAX_CHANGES} "
            f"changes keeping stick-slip at 4-8 MPa, steady sliding at 2 MPa and a 10-20 s recurrence at 8 MPa. "
            f"Calibrated on {', '.join(fitted)}; every other claim is a prediction. r0 is Table 1's 'P' value "
            "changed as the misprint candidate of docs/model.md §9 (a refit unless the change is a power of ten). "
            "See docs/reproduction.md ('What the preset is worth')"
        ),
        fitted,
    )
    for old in PRESET_DIR.glob("pareto-*.json"):
        old.unlink()
    shipped = ["table1", "table1-r0x10", "paper-calibrated"] + (
        ["glass-beads-8mpa"] if "glass-beads-8mpa" in presets() else []
    )
    table, rows = pareto_table(recs, n_targets, n_predictions)
    results, vtable = verdict(claims, shipped)
    pts = stick_slip_points(recs)
    marked = {}
    for p in shipped:
        pr = results[p].per_run
        if all(pr[k].n_events >= 3 for k in SS_RUNS):
            rec = [pr[k].recurrence for k in SS_RUNS]
            th = [pr[k].thickness_drop for k in SS_RUNS]
            spread = "compactivity rise roughly independent of normal stress"
            chi = results[p].cross[spread] if spread in results[p].cross else math.nan
            marked[p] = (sum(rec) / 3, sum(th) / 3, chi)
    figs = conflict_figures(pts, marked)
    audit = audit_screen(recs, claims, args.audit)
    rate = L.rates(all_recs)
    glob = L.rates([r for r in all_recs if isinstance(r, (Rate, Evaluation)) and r.phase == "global"])
    cpu = [r.cpu for r in all_recs if isinstance(r, Evaluation) and r.phase == "global" and r.cpu is not None]
    glob["cpu_per_eval"] = sum(cpu) / len(cpu) if cpu else math.nan  # worker CPU seconds per evaluation
    glob["per_s_two_free_cores"] = 2.0 / glob["cpu_per_eval"] if cpu else math.nan
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "pareto.md").write_text(table)
    (OUT / "pareto.json").write_text(json.dumps(rows, indent=1, default=float))
    (OUT / "verdict.md").write_text(vtable)
    summary = {
        "evaluations": len([r for r in all_recs if isinstance(r, Evaluation)]),
        "valid": len(recs),
        "stick_slip_4_8": len(pts),
        "rate_all": rate,
        "rate_global": glob,
        "screen_audit": audit,
        "stages": sorted({r.stage for r in recs}),
        "presets": shipped,
        "figures": figs,
        "stopped": [r.to_json() for r in all_recs if isinstance(r, Stop)],
    }
    (OUT / "verdict.json").write_text(
        json.dumps(
            {
                "summary": summary,
                "presets": {
                    p: {
                        "params": load_params(p).to_dict(),
                        "met": results[p].met,
                        "score": results[p].score,
                        "misfits": results[p].misfits,
                        "distances": results[p].distances,
                        "per_run": {k: q.to_json() for k, q in results[p].per_run.items()},
                        "cross": results[p].cross,
                        "flags": preset_flags(load_params(p)),
                    }
                    for p in shipped
                },
            },
            indent=1,
            default=float,
        )
    )
    (OUT / "search.md").write_text(search_md(summary, all_recs))
    print(table, vtable, json.dumps(summary, indent=1, default=float), sep="\n")
    if "paper-calibrated" not in presets():
        sys.exit("preset not written")


def search_md(summary, all_recs):
    lines = [
        "# Staged calibration search (`stzlab calibrate data/paper_claims.toml`)",
        "",
        "| stage | phase | evaluations | wall [s] | per s | runs screened / runs |",
        "|---|---|---|---|---|---|",
    ]
    agg = {}
    for r in all_recs:
        if isinstance(r, Rate):
            a = agg.setdefault((r.stage, r.phase.rstrip("0123456789")), [0, 0.0, 0, 0])
            a[0] += r.n
            a[1] += r.wall
            a[2] += r.screened_runs
            a[3] += r.runs
    for (stage, phase), (n, wall, scr, runs) in agg.items():
        lines.append(f"| {stage} | {phase} | {n} | {wall:.0f} | {n / wall:.1f} | {scr} / {runs} |")
    a, g, au = summary["rate_all"], summary["rate_global"], summary["screen_audit"]
    lines += [
        "",
        f"All batches: {a['evaluations']} evaluations in {a['wall']:.0f} s ({a['per_s']:.1f} per s); "
        f"global (parallel) stages: {g['evaluations']} in {g['wall']:.0f} s ({g['per_s']:.1f} per s). "
        "Measured on 2 cores shared with other jobs (load average about 8), so these rates are lower bounds. "
        f"A global evaluation took {g['cpu_per_eval']:.3f} s of worker CPU time on average, i.e. "
        f"{g['per_s_two_free_cores']:.1f} evaluations per s on 2 free cores "
        f"({5000 / g['per_s_two_free_cores'] / 60:.1f} min for 5000; each evaluation = four 200 s runs at "
        "5 µm/s plus one at 5.81 µm/s, runs predicted stable screened out).",
        f"Screening audit: {au['audited']} of {au['screened_runs']} screened runs integrated anyway; "
        f"{au['agree']} had no late events, as predicted.",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
